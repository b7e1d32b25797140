"""Batch engine: many case studies at once, vectorised in numpy, without Drake's per-step overhead.

The same pure functions as the Diagram (:func:`~irb_drake.ik_cycle.ik_cycle`,
:func:`~irb_drake.saturation.saturate_increments`,
:func:`~irb_drake.trajectory.desired_motion`) evaluated on arrays whose first
axis is the run, with the Diagram's timing (see :mod:`irb_drake.diagram`):
sample k holds ``q[k]`` and the command computed from it, and
``q[k+1] = q[k] + sat(dq[k])``.  The logs have the Diagram's names and
shapes with a leading run axis, so :func:`irb_drake.metrics.summarize` applies
to each run; a test holds them equal to the Diagram's to 1e-9.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .cases import Case
from .diagram import LOGGED_SIGNALS, log_array
from .estimator import SingularValueEstimate
from .ik_cycle import ik_cycle, initial_estimate, weighted_jacobian
from .kinematics import kinematics
from .metrics import summarize
from .parameters import stack_settings
from .robot import CONTROL_PERIOD_S, IRB2000, RobotTable
from .saturation import saturate_increments
from .simulation import step_count
from .trajectory import desired_motion

#: Signals that need a full SVD per run and sample (the monitor's); record them only when needed.
MONITOR_SIGNALS = ("singular_values", "jacobian_singular_values")


@dataclass
class BatchResult:
    cases: list[Case]
    logs: dict[str, np.ndarray]  # name -> (runs, samples, ...)

    def run_logs(self, i: int) -> dict[str, np.ndarray]:
        """The logs of run ``i``, as :func:`irb_drake.simulation.simulate` returns them."""
        return {name: data[i] if name != "t" else data for name, data in self.logs.items()}

    def summaries(self, period_s: float = CONTROL_PERIOD_S) -> list[dict]:
        """:func:`irb_drake.metrics.summarize` of every run (needs every signal recorded)."""
        return [summarize(case, self.run_logs(i), period_s=period_s) for i, case in enumerate(self.cases)]


def simulate_batch(
    cases: Iterable[Case],
    *,
    record: Iterable[str] | None = None,
    period_s: float = CONTROL_PERIOD_S,
    robot: RobotTable = IRB2000,
) -> BatchResult:
    """Simulate cases that last the same number of control periods, all at once.

    ``record`` names the signals to keep (default: all of
    :data:`irb_drake.diagram.LOGGED_SIGNALS`); leaving out the monitor's
    singular values saves a full SVD per run and sample.
    """
    cases = list(cases)
    steps = {step_count(c.duration, period_s) for c in cases}
    if len(steps) != 1:
        raise ValueError(f"cases in one batch must last the same number of periods, got {sorted(steps)}")
    steps = steps.pop()
    record = tuple(LOGGED_SIGNALS) if record is None else tuple(record)
    unknown = set(record) - set(LOGGED_SIGNALS)
    if unknown:
        raise ValueError(f"unknown signals {sorted(unknown)}")

    settings = stack_settings([c.ik.cycle_settings() for c in cases])
    q = np.array([c.q0 for c in cases])
    dp = np.array([c.dp for c in cases])
    duration = np.array([c.duration for c in cases])
    blend = np.array([c.blend for c in cases])
    start = kinematics(q, robot)
    R_d = start.R
    estimate: SingularValueEstimate = initial_estimate(q, settings, robot)
    n = len(cases)
    logs = {name: [] for name in record}

    for k in range(steps + 1):
        p_d, v_d = desired_motion(np.full(n, k * period_s), start.p_m, dp, duration, blend)
        cycle = ik_cycle(q, p_d, R_d, v_d, estimate, settings, period_s=period_s, robot=robot)
        applied = saturate_increments(q, cycle.joint_increments_rad, period_s, robot)
        for name, value in _signals(record, q, p_d, cycle, applied, period_s, robot).items():
            logs[name].append(value)
        q = q + applied.dq_rad
        estimate = cycle.estimate

    out = {"t": np.arange(steps + 1) * period_s}
    out.update({name: log_array(name, np.stack(values, axis=1)) for name, values in logs.items()})
    return BatchResult(cases, out)


def _signals(record, q, p_d, cycle, applied, period_s, robot) -> dict[str, np.ndarray]:
    """The recorded signals of one sample, each (runs, size), with the Diagram's port values."""
    makers = {
        "q": lambda: q,
        "qdot": lambda: applied.dq_rad / period_s,
        "speed_saturated": lambda: applied.speed_saturated,
        "range_clamped": lambda: applied.range_clamped,
        "qdot_command": lambda: cycle.joint_velocity_rad_s,
        "damping": lambda: cycle.damping[:, None],
        "wrist_weight": lambda: cycle.wrist_weight[:, None],
        "feedback_shaping": lambda: cycle.feedback_shaping[:, None],
        "sigma_estimates": lambda: np.stack([cycle.estimate.sigma5, cycle.estimate.sigma6], axis=-1),
        "translation_error": lambda: cycle.pose_error[:, :3],
        "orientation_error": lambda: cycle.pose_error[:, 3:],
        "estimate_crossing": lambda: cycle.crossed[:, None],
        "damping_fallback": lambda: cycle.damping_fallback[:, None],
        "fault": lambda: cycle.fault[:, None],
        "p_desired": lambda: p_d,
        "singular_values": lambda: np.linalg.svd(weighted_jacobian(q, cycle.wrist_weight, robot), compute_uv=False),
        "jacobian_singular_values": lambda: np.linalg.svd(kinematics(q, robot).J, compute_uv=False),
    }
    return {name: np.array(makers[name](), dtype=float) for name in record}
