"""Closed-form inverse kinematics of the IRb 2000 (position and orientation of frame 6).

Not part of the paper's controller: used to find the configuration that
realises a desired pose exactly (the singular values *along the desired
path*, the reach of a target, test references).  With the notation of
:mod:`irb_drake.model.kinematics`:

* wrist centre ``p_wc = p - d6 a``; joint 1 from ``p_wc = (r s1, -r c1, h)``
  with the arm reaching forward (``r < 0``), ``q1 = atan2(-x, y)``;
* joints 2 and 3 from the planar two-link problem in the arm plane: the forearm
  is the vector ``(a3, d4)`` of length ``L`` at angle ``phi = atan2(a3, d4)``,
  so ``cos(q3 + phi) = (r^2 + h^2 - a2^2 - L^2) / (2 a2 L)``, taking the
  ``q3 + phi < 0`` branch that the joint range allows;
* joints 4-6 from ``R_A^T R = RotZ(q4) RotY(-q5) RotZ(q6)``, two branches
  ``(q4, q5, q6)`` and ``(q4 + pi, -q5, q6 + pi)``; the one nearest to a
  reference configuration is returned.  At ``q5 = 0`` only ``q4 + q6`` is
  defined and ``q4`` is kept from the reference.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from irb_drake.model.kinematics import kinematics
from irb_drake.model.robot import IRB2000, RobotTable

#: Below this sin(q5) the wrist is treated as singular (q4 kept from the reference).
WRIST_SINGULAR_SIN = 1e-9
#: Below this distance of the wrist centre from the joint 1 axis [m], q1 is kept.
SHOULDER_SINGULAR_M = 1e-9


class IKSolution(NamedTuple):
    q_rad: np.ndarray  # (6,) joint angles; the nearest solution when not reachable
    reachable: bool  # the pose is reachable within the joint ranges
    reason: str  # "" when reachable, else what prevents it


def _angle_diff(angle, reference):
    """``angle - reference`` wrapped into [-pi, pi)."""
    return (np.asarray(angle) - reference + np.pi) % (2 * np.pi) - np.pi


def _nearest_angle(angle: float, reference: float) -> float:
    return reference + _angle_diff(angle, reference)


def _into_range(q: np.ndarray, robot: RobotTable) -> tuple[np.ndarray, list[int]]:
    """Shift joints 4 and 6 by 2 pi where that brings them into range; list joints 1..6 still outside."""
    q = q.copy()
    lo, hi = robot.lower_limits, robot.upper_limits
    for i in (3, 5):
        for shift in (-2 * np.pi, 2 * np.pi):
            if not lo[i] <= q[i] <= hi[i] and lo[i] <= q[i] + shift <= hi[i]:
                q[i] += shift
    tol = 1e-12
    return q, [i + 1 for i in range(6) if not lo[i] - tol <= q[i] <= hi[i] + tol]


def _wrist_solutions(R_W: np.ndarray, q_ref: np.ndarray) -> list[np.ndarray]:
    """(q4, q5, q6) with RotZ(q4) RotY(-q5) RotZ(q6) = R_W, joints 4 and 6 nearest the reference."""
    s5 = np.hypot(R_W[0, 2], R_W[1, 2])
    if s5 < WRIST_SINGULAR_SIN:
        q4 = q_ref[3]
        candidates = [(q4, 0.0, np.arctan2(R_W[1, 0], R_W[0, 0]) - q4)]
    else:
        q5 = np.arctan2(s5, R_W[2, 2])
        q4 = np.arctan2(-R_W[1, 2], -R_W[0, 2])
        q6 = np.arctan2(-R_W[2, 1], R_W[2, 0])
        candidates = [(q4, q5, q6), (q4 + np.pi, -q5, q6 + np.pi)]
    return [np.array([_nearest_angle(a, q_ref[3]), b, _nearest_angle(c, q_ref[5])]) for a, b, c in candidates]


def inverse_kinematics(
    p_m: np.ndarray, R: np.ndarray, q_reference: np.ndarray, robot: RobotTable = IRB2000
) -> IKSolution:
    """Joint angles that put frame 6 at position ``p_m`` [m] with orientation ``R``.

    ``q_reference`` [rad] selects among the solutions: joint 1 and the wrist
    angles are taken nearest to it (joints 4 and 6 modulo 2 pi).  When the pose
    is out of reach the returned configuration stretches the arm towards it and
    ``reachable`` is False.
    """
    p = np.asarray(p_m, dtype=float)
    R = np.asarray(R, dtype=float)
    q_ref = np.asarray(q_reference, dtype=float)
    a2, a3, d4, d6 = robot.a2_m, robot.a3_m, robot.d4_m, robot.d6_m
    reasons = []

    x, y, z = p - d6 * R[:, 2]
    if np.hypot(x, y) < SHOULDER_SINGULAR_M:
        q1_candidates = [q_ref[0]]
    else:  # reaching forward (r < 0) or back over the shoulder (r > 0)
        q1_candidates = [np.arctan2(-x, y), np.arctan2(x, -y)]

    L = np.hypot(a3, d4)
    phi = np.arctan2(a3, d4)
    cos_gamma = (x**2 + y**2 + z**2 - a2**2 - L**2) / (2 * a2 * L)
    if abs(cos_gamma) > 1:
        reasons.append(f"wrist centre {np.sqrt(x**2 + y**2 + z**2):.3f} m from the shoulder is out of reach")
        cos_gamma = np.clip(cos_gamma, -1.0, 1.0)
    gamma = -np.arccos(cos_gamma)  # q3 + phi < 0 within the joint range
    q3 = gamma - phi

    best: tuple[tuple[int, float], np.ndarray, list[int]] | None = None
    for q1 in q1_candidates:
        r = x * np.sin(q1) - y * np.cos(q1)
        q2 = np.arctan2(r, z) - np.arctan2(L * np.sin(gamma), a2 + L * np.cos(gamma))
        R_A = kinematics(np.array([q1, q2, q3, 0.0, 0.0, 0.0]), robot).R  # R_W = I at q4..6 = 0
        for wrist in _wrist_solutions(R_A.T @ R, q_ref):
            q, outside = _into_range(np.concatenate([[q1, q2, q3], wrist]), robot)
            cost = (len(outside), float(np.sum(_angle_diff(q, q_ref) ** 2)))
            if best is None or cost < best[0]:
                best = (cost, q, outside)
    assert best is not None  # every candidate of joint 1 has wrist solutions
    _, q, outside = best
    if outside:
        if len(outside) == 1:
            reasons.append(f"joint {outside[0]} outside its range")
        else:
            reasons.append("joints " + ", ".join(map(str, outside)) + " outside their ranges")
    return IKSolution(q, not reasons, "; ".join(reasons))
