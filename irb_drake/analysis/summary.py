"""The summary of a run, computed from its logs: :class:`RunSummary`, the fields of ``summary.json``."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass

import numpy as np

from irb_drake.control.faults import fault_names
from irb_drake.control.feedback import orientation_errors
from irb_drake.io.cases import Case
from irb_drake.model.inverse_kinematics import inverse_kinematics
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel, kinematics
from irb_drake.model.robot import CONTROL_PERIOD_S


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


# --- metrics shared by run, reproduce, compare, soak and sweep; leading dimensions are runs -------------


def applied_joint_velocities(logs: dict[str, np.ndarray]) -> np.ndarray:
    """The joint velocities applied during the run [rad/s]: samples 0..n-1 (the last acts after ``t_f``)."""
    return logs["qdot"][..., :-1, :]


def peak_joint_speeds(qdot_rad_s: np.ndarray) -> np.ndarray:
    """Largest ``|qdot|`` per joint over the samples (axis -2) [rad/s]; zero for an empty run."""
    qdot = np.abs(np.asarray(qdot_rad_s))
    return qdot.max(axis=-2) if qdot.shape[-2] else np.zeros(qdot.shape[:-2] + qdot.shape[-1:])


def error_norms(logs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``|e_t|`` [m] and ``|e_o|`` [rad] (eq. 26) per sample, from the controller's logged errors."""
    return np.linalg.norm(logs["translation_error"], axis=-1), np.linalg.norm(logs["orientation_error"], axis=-1)


def tracking_error_norms(
    q0_rad: np.ndarray, q_rad: np.ndarray, p_desired_m: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Translation and orientation error norms [m], [rad] of the IRb 2000 at ``q_rad`` (..., 6).

    From the joint angles, whatever controller produced them: the desired position ``p_desired_m``
    (..., 3) and the start orientation, held along the line, of ``q0_rad`` (6,) or one start per
    leading index of ``q_rad`` with its sample axis removed.
    """
    k = kinematics(q_rad)
    R_d = kinematics(np.asarray(q0_rad, dtype=float)).R
    if R_d.ndim < k.R.ndim:
        R_d = np.expand_dims(R_d, axis=tuple(range(R_d.ndim - 2, k.R.ndim - 2)))
    e_t = np.linalg.norm(np.asarray(p_desired_m) - k.p_m, axis=-1)
    e_o = np.linalg.norm(orientation_errors(k.R, R_d), axis=-1)
    return e_t, e_o


def time_flagged_s(flags: np.ndarray, period_s: float) -> np.ndarray:
    """Time during which any joint's flag is set [s]: ``flags`` (..., samples, joints)."""
    return np.asarray(flags, dtype=bool).any(axis=-1).sum(axis=-1) * period_s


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


@dataclass(frozen=True)
class RunSummary:
    """What a run did (the fields of ``summary.json``, documented in the README).

    Joints are numbered 1..6 in the interval lists, as a reader counts them.
    """

    case: str
    scheme: str
    estimator: str
    feedback_gain_1_s: float
    steps: int
    period_s: float
    final_time_s: float
    final_translation_error_m: float
    final_orientation_error_rad: float
    max_translation_error_m: float
    max_orientation_error_rad: float
    peak_joint_speed_rad_s: list[float]
    peak_speed_fraction_of_limit: list[float]
    saturation_intervals_s: list[list]  # [joint 1..6, t_start, t_end]
    range_limit_intervals_s: list[list]  # [joint 1..6, t_start, t_end]
    min_sigma6: float
    time_of_min_sigma6_s: float
    min_sigma6_unweighted: float
    sigma_crossings_s: list[float]
    max_sigma6_estimate_error: float
    max_damping: float
    min_wrist_weight: float
    damping_fallback_count: int
    fault_count: int
    fault_intervals_s: list[list]  # [t_start, t_end, [fault names]]
    target_reachable: bool | None  # None: no closed-form inverse kinematics for this arm
    target_unreachable_reason: str
    target_reached: bool
    joint_displacement_rad: list[float]
    joint_names: list[str]  # the controlled joints, 1..n

    def to_dict(self) -> dict:
        """The fields as plain JSON values, in their documented order."""
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2) + "\n"

    @classmethod
    def from_dict(cls, data: dict) -> RunSummary:
        names = [f.name for f in dataclasses.fields(cls)]
        missing = sorted(set(names) - set(data))
        extra = sorted(set(data) - set(names))
        if missing or extra:
            raise ValueError(f"not a run summary: missing {missing}, unknown {extra}")
        return cls(**{name: data[name] for name in names})

    @classmethod
    def from_json(cls, text: str) -> RunSummary:
        """Inverse of :meth:`to_json`."""
        return cls.from_dict(json.loads(text))


def summarize(
    case: Case,
    logs: dict[str, np.ndarray],
    *,
    period_s: float = CONTROL_PERIOD_S,
    model: KinematicModel = IRB2000_KINEMATICS,
) -> RunSummary:
    """The run's :class:`RunSummary`.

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
    peak = peak_joint_speeds(applied_joint_velocities(logs))
    e_t_norm, e_o_norm = error_norms(logs)
    sigma6_true = logs["singular_values"][:, 5]
    sigma6_plain = logs["jacobian_singular_values"][:, 5]
    sigma6_hat = logs["sigma_estimates"][:, 1]
    i_min = int(np.argmin(sigma6_true))
    crossings = t[logs["estimate_crossing"]]
    if model is IRB2000_KINEMATICS:
        reachable, reason = target_reachability(case)
    else:
        reachable, reason = None, f"no closed-form inverse kinematics for {model.name}"
    return RunSummary(
        case=case.name,
        scheme=case.ik.scheme,
        estimator=case.ik.estimator,
        feedback_gain_1_s=case.ik.feedback_gain,
        steps=len(t) - 1,
        period_s=period_s,
        final_time_s=round(float(t[-1]), 9),
        final_translation_error_m=float(e_t_norm[-1]),
        final_orientation_error_rad=float(e_o_norm[-1]),
        max_translation_error_m=float(e_t_norm.max()),
        max_orientation_error_rad=float(e_o_norm.max()),
        peak_joint_speed_rad_s=[float(x) for x in peak],
        peak_speed_fraction_of_limit=[float(x) for x in peak / model.speed_limits_rad_s],
        saturation_intervals_s=flag_intervals(logs["speed_saturated"][moving], t, period_s),
        range_limit_intervals_s=flag_intervals(logs["range_clamped"][moving], t, period_s),
        min_sigma6=float(sigma6_true[i_min]),
        time_of_min_sigma6_s=round(float(t[i_min]), 9),
        min_sigma6_unweighted=float(sigma6_plain.min()),
        sigma_crossings_s=[round(float(x), 9) for x in crossings],
        max_sigma6_estimate_error=float(np.abs(sigma6_hat - sigma6_true).max()),
        max_damping=float(logs["damping"].max()),
        min_wrist_weight=float(logs["wrist_weight"].min()),
        damping_fallback_count=int(logs["damping_fallback"].sum()),
        fault_count=int((logs["fault"] != 0).sum()),
        fault_intervals_s=fault_intervals(t, logs["fault"], period_s),
        target_reachable=reachable,
        target_unreachable_reason=reason,
        target_reached=bool(e_t_norm[-1] <= REACHED_TOLERANCE_M and e_o_norm[-1] <= REACHED_TOLERANCE_RAD),
        joint_displacement_rad=[float(x) for x in logs["q"][-1] - logs["q"][0]],
        joint_names=list(getattr(model, "joint_names", [f"joint_{j}" for j in range(1, model.num_joints + 1)])),
    )
