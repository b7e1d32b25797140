"""Run a case: build its Diagram, simulate it with Drake's Simulator, collect the logs."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import Simulator

from .cases import Case
from .diagram import CaseDiagram, build_case_diagram, collect_logs
from .metrics import summarize
from .robot import CONTROL_PERIOD_S


@dataclass
class CaseResult:
    """Logs (name -> array, first axis the sample) and the summary of one run."""

    case: Case
    logs: dict[str, np.ndarray]
    summary: dict
    wall_time_s: float


def step_count(duration_s: float, period_s: float = CONTROL_PERIOD_S) -> int:
    """Control periods needed to cover ``duration_s``: the run ends at the first sample at or after it."""
    return max(1, math.ceil(duration_s / period_s - 1e-9))


def simulate(built: CaseDiagram, steps: int) -> dict[str, np.ndarray]:
    """Advance the Simulator through ``steps`` control periods; return ``steps + 1`` samples per log.

    The simulation stops half a period after ``t_steps``, so the sample at
    ``t_steps`` is logged whatever the rounding of ``steps * T``, and no sample
    after it is.
    """
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    simulator.AdvanceTo((steps + 0.5) * built.period_s)
    logs = collect_logs(built.loggers, simulator.get_context())
    count = {len(v) for v in logs.values()}
    if count != {steps + 1}:
        raise RuntimeError(f"expected {steps + 1} samples per log, got {sorted(count)}")
    return logs


def run_case(case: Case, *, period_s: float = CONTROL_PERIOD_S) -> CaseResult:
    """Simulate ``case`` over its duration and summarise it (see :func:`irb_drake.metrics.summarize`)."""
    start = time.perf_counter()
    built = build_case_diagram(case, period_s=period_s)
    logs = simulate(built, step_count(case.duration, period_s))
    wall = time.perf_counter() - start
    return CaseResult(case, logs, summarize(case, logs, period_s=period_s), wall)
