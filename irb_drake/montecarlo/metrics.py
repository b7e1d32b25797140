"""What the study measures of each run, from its logs, for many runs at once.

Every scheme's runs are measured the same way, from the logged joint angles
and the desired positions (the batch engine's logs and the Diagram's have the
same names, :mod:`irb_drake.io.log_signals`).  Positions and singular values come from the arm's kinematics
and a full SVD of the Jacobian at the logged angles, each started from the previous sample's
(:func:`irb_drake.loop.trajectory_measures.trajectory_measures`).  The estimate
columns exist for the schemes of our controller only (NaN otherwise, null in the dataset).
"""

from __future__ import annotations

import numpy as np

from irb_drake.analysis.summary import (
    applied_joint_velocities,
    peak_joint_speeds,
    time_flagged_s,
)
from irb_drake.control.feedback import orientation_errors
from irb_drake.loop.trajectory_measures import trajectory_measures
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel

#: Columns every run has, with their meaning (documented in docs/study.md from here).
RUN_METRICS = {
    "final_translation_error_m": "|p_d - p| at the last sample [m]",
    "final_orientation_error_rad": "orientation error norm at the last sample [rad]",
    "max_translation_error_m": "largest |p_d - p| over the run [m]",
    "peak_speed_fraction": "largest |qdot_i| / qdot_max_i over joints and samples (1: at a limit)",
    "time_saturated_s": "time during which any joint ran at its speed limit [s]",
    "time_at_range_limit_s": "time during which any joint was held at its range limit [s]",
    "min_sigma6": "smallest sigma6 of the Jacobian along the run: how close it came",
    "time_singular_s": "time with sigma6 of the Jacobian below epsilon [s]",
}
#: Columns of the schemes of our controller only (NaN for the others).
ESTIMATE_METRICS = {
    "crossings_detected": "sigma5/sigma6 estimate swaps (eq. 17)",
    "estimate_misses": (
        "episodes in which sigma6_hat lies nearer sigma5 than sigma6 while sigma6 < epsilon (sigma5, sigma6 of "
        "the matrix the estimator tracks, W J, by a full SVD): the estimate follows the other singular value"
    ),
    "time_estimate_missed_s": "time within such episodes [s]",
    "faulted": "whether the fault gate tripped in the run",
}
#: The metrics that are counts, and flags: stored as integers and booleans.
COUNT_METRICS = ("crossings_detected", "estimate_misses")
FLAG_METRICS = ("faulted",)


def run_metrics(
    logs: dict[str, np.ndarray],
    epsilon: float,
    period_s: float,
    weighted: bool = False,
    model: KinematicModel = IRB2000_KINEMATICS,
) -> dict[str, np.ndarray]:
    """The metrics of runs of ``model``'s arm whose logs have a leading run axis: ``logs[...]`` (runs, samples, ...),
    the first sample of ``q`` the start, whose orientation the line holds.

    With ``logs["sigma_estimates"]`` present, the estimate metrics too, against the singular values of
    the matrix the estimator tracks: ``W J`` with the logged ``wrist_weight`` when ``weighted``, else ``J``.
    """
    q, p_d = logs["q"], logs["p_desired"]
    runs = q.shape[0]
    with_estimates = "sigma_estimates" in logs
    weights = logs["wrist_weight"] if with_estimates and weighted else None
    positions, ends, sigma, weighted_sigma = trajectory_measures(model, q, weights, model.wrist_joints)
    position_errors = np.linalg.norm(p_d - positions, axis=-1)
    e_t = position_errors[:, -1]
    e_o = np.linalg.norm(orientation_errors(ends[:, 1], ends[:, 0]), axis=-1)
    moving = slice(0, q.shape[1] - 1)  # the last sample's command acts after the run
    peaks = peak_joint_speeds(applied_joint_velocities(logs)) / model.speed_limits_rad_s
    out = {
        "final_translation_error_m": e_t,
        "final_orientation_error_rad": e_o,
        "max_translation_error_m": position_errors.max(axis=-1),
        "peak_speed_fraction": peaks.max(axis=-1),
        "time_saturated_s": time_flagged_s(logs["speed_saturated"][:, moving], period_s),
        "time_at_range_limit_s": time_flagged_s(logs["range_clamped"][:, moving], period_s),
        "min_sigma6": sigma[..., 5].min(axis=-1),
        "time_singular_s": (sigma[:, moving, 5] < epsilon).sum(axis=-1) * period_s,
    }
    if not with_estimates:
        out.update({name: np.full(runs, np.nan) for name in ESTIMATE_METRICS})
        return out
    tracked = weighted_sigma if weighted_sigma is not None else sigma
    sigma5, sigma6, estimate = tracked[..., 4], tracked[..., 5], logs["sigma_estimates"][..., 1]
    missed = (np.abs(estimate - sigma5) < np.abs(estimate - sigma6)) & (sigma6 < epsilon)
    episodes = missed[:, 0].astype(int) + (missed[:, 1:] & ~missed[:, :-1]).sum(axis=-1)
    out.update(
        {
            "crossings_detected": logs["estimate_crossing"].sum(axis=-1).astype(float),
            "estimate_misses": episodes.astype(float),
            "time_estimate_missed_s": missed[:, moving].sum(axis=-1) * period_s,
            "faulted": (logs["fault"] != 0).any(axis=-1).astype(float),
        }
    )
    return out
