"""Run a case: build its Diagram, simulate it with Drake's Simulator, collect the logs."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from pydrake.systems.analysis import Simulator

from irb_drake.analysis.summary import RunSummary, summarize
from irb_drake.io.cases import Case, step_count
from irb_drake.io.validation import check_joint_positions
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.sim.builders import CaseDiagram, build_case_diagram

if TYPE_CHECKING:
    pass


@dataclass
class CaseResult:
    """Logs (name -> array, first axis the sample) and the summary of one run."""

    case: Case
    logs: dict[str, np.ndarray]
    summary: RunSummary
    wall_time_s: float


#: Simulated time between two calls of a run's progress callback [s].
PROGRESS_EVERY_S = 0.25
#: A callback told the simulated time and the run's end time [s].
Progress = Callable[[float, float], None]


def simulate(built: CaseDiagram, steps: int, progress: Progress | None = None) -> dict[str, np.ndarray]:
    """Advance the Simulator through ``steps`` control periods; return ``steps + 1`` samples per log.

    The simulation stops half a period after ``t_steps``, so the sample at
    ``t_steps`` is logged whatever the rounding of ``steps * T``, and no sample
    after it is.  ``progress(t, end)`` is called every :data:`PROGRESS_EVERY_S`
    of simulated time (the Diagram is discrete: where it stops between
    periods changes nothing).
    """
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    end = (steps + 0.5) * built.period_s
    if progress is not None:
        t = PROGRESS_EVERY_S
        while t < end:
            simulator.AdvanceTo(t)
            progress(t, end)
            t += PROGRESS_EVERY_S
    simulator.AdvanceTo(end)
    logs = built.collect_logs(simulator.get_context())
    count = {len(v) for v in logs.values()}
    if count != {steps + 1}:
        raise RuntimeError(f"expected {steps + 1} samples per log, got {sorted(count)}")
    return logs


def case_model(case: Case) -> KinematicModel:
    """The kinematic model of the case's arm, with ``q0`` checked against its joints and ranges.

    The IRb 2000's closed form without a ``[robot]`` table; else the arm's URDF or SDF through
    MultibodyPlant (read once per process).  Bad robot input raises :class:`~irb_drake.errors.InputError`.
    """
    if case.robot is None:
        return IRB2000_KINEMATICS
    from irb_drake.model.plant_kinematics import robot_model  # MultibodyPlant: only a [robot] case needs it

    model = robot_model(case.robot)
    check_joint_positions("q0", list(case.q0), model)
    return model


def run_case(case: Case, *, period_s: float = CONTROL_PERIOD_S, progress: Progress | None = None) -> CaseResult:
    """Simulate ``case`` over its duration and summarise it (see :func:`irb_drake.analysis.summary.summarize`);
    ``progress`` as :func:`simulate`'s."""
    model = case_model(case)
    start = time.perf_counter()
    built = build_case_diagram(case, period_s=period_s, model=model)
    logs = simulate(built, step_count(case.duration, period_s), progress)
    wall = time.perf_counter() - start
    return CaseResult(case, logs, summarize(case, logs, period_s=period_s, model=model), wall)
