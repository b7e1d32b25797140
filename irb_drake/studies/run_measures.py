"""What the paper report measures on the runs' logs and summaries, for the rows of every trajectory."""

from __future__ import annotations

import numpy as np

from irb_drake.analysis.desired_path import singular_region
from irb_drake.control.weighting import weighted_jacobians
from irb_drake.model.kinematics import kinematics
from irb_drake.sim.simulation import CaseResult
from irb_drake.studies.paper_numbers import SHAPED


def joint_intervals(intervals) -> str:
    if not intervals:
        return "none"
    return "; ".join(f"joint {j} {a:.3f}-{b:.3f} s" for j, a, b in intervals)


def mean_or_nan(x: np.ndarray) -> float:
    return float(x.mean()) if x.size else float("nan")


def first_zero_crossing_s(t: np.ndarray, x: np.ndarray) -> float:
    """When ``x`` first changes sign, interpolated linearly between the two samples around it [s]."""
    k = np.flatnonzero(np.sign(x[1:]) != np.sign(x[:-1]))
    if not k.size:
        return float("nan")
    i = int(k[0])
    return float(t[i] + (t[i + 1] - t[i]) * x[i] / (x[i] - x[i + 1]))


def u6_translation_in_region(logs, epsilon: float) -> float:
    """The mean norm of the translation part of u6, the output direction of the smallest singular value of the
    matrix the controller inverts (``W J``, or ``J`` unweighted), over the samples inside the singular region."""
    inside = singular_region(logs, epsilon)
    q = logs["q"][inside]
    if not len(q):
        return float("nan")
    J = kinematics(q).J
    if "wrist_weight" in logs:  # along the logged direction where the run logs it, else the wrist normal of eq. 23
        directions = logs["weighting_direction"][inside] if "weighting_direction" in logs else None
        J = weighted_jacobians(J, logs["wrist_weight"][inside], directions=directions)
    return float(np.linalg.norm(np.linalg.svd(J)[0][:, :3, 5], axis=1).mean())


def branch_gap(results: dict[str, CaseResult], joint: int = 3) -> float:
    """How far apart the two readings' DLS runs with feedback end in joint ``joint`` (0-based) [rad]."""
    unshaped, shaped = results["traj1-dls-fb"].logs["q"][-1], results[SHAPED["traj1-dls-fb"]].logs["q"][-1]
    return float(abs(unshaped[joint] - shaped[joint]))


def peak_joint_speed(summary) -> tuple[float, int]:
    peaks = summary.peak_joint_speed_rad_s
    j = int(np.argmax(peaks))
    return peaks[j], j + 1
