"""Summary figures of a run, computed from its logs (pure functions)."""

from __future__ import annotations

import numpy as np

from irb_drake.control.faults import fault_names
from irb_drake.io.cases import Case
from irb_drake.model.inverse_kinematics import inverse_kinematics
from irb_drake.model.kinematics import kinematics
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000


def boolean_intervals(t_s: np.ndarray, flags: np.ndarray, period_s: float) -> list[tuple[float, float]]:
    """``[(t_start, t_end), ...]`` of the runs of True in ``flags``.

    Sample k stands for ``[t_k, t_k + T)``, so an interval ends one period
    after its last flagged sample.
    """
    edges = np.diff(np.concatenate([[0], np.asarray(flags, dtype=int), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    return [(float(t_s[a]), float(t_s[b - 1]) + period_s) for a, b in zip(starts, ends, strict=True)]


def flag_intervals(flags: np.ndarray, t_s: np.ndarray, period_s: float) -> list[list]:
    """Intervals where per-joint flags (samples, joints) are set: ``[[joint 1..6, t_start, t_end], ...]``.

    Sorted by start time, then joint; times rounded to the microsecond.
    """
    flags = np.asarray(flags, dtype=bool)
    intervals = [
        [j + 1, round(a, 6), round(b, 6)]
        for j in range(flags.shape[1])
        for a, b in boolean_intervals(t_s, flags[:, j], period_s)
    ]
    return sorted(intervals, key=lambda x: (x[1], x[0]))


#: The final pose counts as reached within these errors [m], [rad].
REACHED_TOLERANCE_M = 0.005
REACHED_TOLERANCE_RAD = 0.01


def fault_intervals(t_s: np.ndarray, fault: np.ndarray, period_s: float) -> list[list]:
    """``[[t_start, t_end, [fault names]], ...]`` of the samples with a nonzero fault mask."""
    codes = np.asarray(fault, dtype=np.int64).reshape(-1)
    out = []
    for a, b in boolean_intervals(t_s, codes != 0, period_s):
        inside = codes[(t_s >= a - 1e-12) & (t_s < b - 1e-12)]
        names = sorted({name for code in np.unique(inside) for name in fault_names(int(code))})
        out.append([round(a, 6), round(b, 6), names])
    return out


def target_reachability(case: Case) -> tuple[bool, str]:
    """Whether the final desired pose can be reached within the joint ranges, and if not why."""
    q0 = np.array(case.q0)
    start = kinematics(q0)
    solution = inverse_kinematics(start.p_m + np.array(case.dp), start.R, q0)
    return solution.reachable, solution.reason


def summarize(case: Case, logs: dict[str, np.ndarray], *, period_s: float = CONTROL_PERIOD_S) -> dict:
    """The run's summary (the fields of ``summary.json``).

    Velocities and saturation are those applied during the run, samples
    0..n-1 (the command of the last sample acts after ``t_f``); errors and joint
    displacement are at the last sample, ``t_f = n T``.  The true singular
    values are those of the matrix the controller inverts (``W J``) from the
    monitor's full SVD; the estimate error compares the controller's updated
    sigma6 estimate with it at every sample.  ``target_reachable`` asks the
    closed-form inverse kinematics whether the final desired pose lies in the
    workspace within the joint ranges; ``target_reached`` whether the final
    errors are within 5 mm and 0.01 rad.
    """
    t = logs["t"]
    moving = slice(0, len(t) - 1)
    qdot = logs["qdot"][moving]
    peak = np.abs(qdot).max(axis=0) if len(qdot) else np.zeros(6)
    sigma6_true = logs["singular_values"][:, 5]
    sigma6_plain = logs["jacobian_singular_values"][:, 5]
    sigma6_hat = logs["sigma_estimates"][:, 1]
    i_min = int(np.argmin(sigma6_true))
    e_t = logs["translation_error"][-1]
    e_o = logs["orientation_error"][-1]
    crossings = t[logs["estimate_crossing"]]
    reachable, reason = target_reachability(case)
    return {
        "case": case.name,
        "scheme": case.ik.scheme,
        "estimator": case.ik.estimator,
        "feedback_gain_1_s": case.ik.feedback_gain,
        "steps": len(t) - 1,
        "period_s": period_s,
        "final_time_s": round(float(t[-1]), 9),
        "final_translation_error_m": float(np.linalg.norm(e_t)),
        "final_orientation_error_rad": float(np.linalg.norm(e_o)),
        "max_translation_error_m": float(np.linalg.norm(logs["translation_error"], axis=1).max()),
        "max_orientation_error_rad": float(np.linalg.norm(logs["orientation_error"], axis=1).max()),
        "peak_joint_speed_rad_s": [float(x) for x in peak],
        "peak_speed_fraction_of_limit": [float(x) for x in peak / IRB2000.speed_limits],
        "saturation_intervals_s": flag_intervals(logs["speed_saturated"][moving], t, period_s),
        "range_limit_intervals_s": flag_intervals(logs["range_clamped"][moving], t, period_s),
        "min_sigma6": float(sigma6_true[i_min]),
        "time_of_min_sigma6_s": round(float(t[i_min]), 9),
        "min_sigma6_unweighted": float(sigma6_plain.min()),
        "sigma_crossings_s": [round(float(x), 9) for x in crossings],
        "max_sigma6_estimate_error": float(np.abs(sigma6_hat - sigma6_true).max()),
        "max_damping": float(logs["damping"].max()),
        "min_wrist_weight": float(logs["wrist_weight"].min()),
        "damping_fallback_count": int(logs["damping_fallback"].sum()),
        "fault_count": int((logs["fault"] != 0).sum()),
        "fault_intervals_s": fault_intervals(t, logs["fault"], period_s),
        "target_reachable": reachable,
        "target_unreachable_reason": reason,
        "target_reached": bool(
            np.linalg.norm(e_t) <= REACHED_TOLERANCE_M and np.linalg.norm(e_o) <= REACHED_TOLERANCE_RAD
        ),
        "joint_displacement_rad": [float(x) for x in logs["q"][-1] - logs["q"][0]],
    }
