"""Closed-form inverse kinematics of the IRb 2000 (position and orientation of frame 6).

Not part of the paper's controller: used to find the configuration that
realises a desired pose exactly (the singular values *along the desired
path*, the reach of a target, the study's trajectories, test references).  With the notation of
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

One compiled function, :func:`closed_form_inverse`, solves one pose without the GIL (the study draws its
trajectories with it, :mod:`irb_drake.montecarlo.singular_lines`); :func:`inverse_kinematics` presents it
with the reasons a pose is out of reach.
"""

from __future__ import annotations

from typing import NamedTuple

import cython
import numpy as np
from cython.cimports.irb_drake.libm import acos, atan2, cos, fmod, hypot, pi, sin

from irb_drake.model.kinematics import geometry_of
from irb_drake.model.robot import IRB2000, RobotTable

#: Below this sin(q5) the wrist is treated as singular (q4 kept from the reference).
WRIST_SINGULAR_SIN = 1e-9
#: Below this distance of the wrist centre from the joint 1 axis [m], q1 is kept.
SHOULDER_SINGULAR_M = 1e-9
#: A joint this far beyond its range [rad] still counts as inside (rounding).
RANGE_TOLERANCE_RAD = 1e-12
#: The bit of :func:`closed_form_inverse`'s result that says the wrist centre is out of reach; bit ``i + 1`` says
#: joint ``i + 1`` (1..6) is outside its range.
OUT_OF_REACH = 1

# the same values, as C constants of the compiled solver
_WRIST_SINGULAR = cython.declare(cython.double, WRIST_SINGULAR_SIN)
_SHOULDER_SINGULAR = cython.declare(cython.double, SHOULDER_SINGULAR_M)
_RANGE_TOLERANCE = cython.declare(cython.double, RANGE_TOLERANCE_RAD)
_OUT_OF_REACH = cython.declare(cython.int, OUT_OF_REACH)


class IKSolution(NamedTuple):
    q_rad: np.ndarray  # (6,) joint angles; the nearest solution when not reachable
    reachable: bool  # the pose is reachable within the joint ranges
    reason: str  # "" when reachable, else what prevents it


def _angle_diff(angle, reference):
    """``angle - reference`` wrapped into [-pi, pi) (the floored remainder, as Python's and numpy's ``%``)."""
    x = fmod(angle - reference + pi, 2 * pi)
    if x < 0:
        x += 2 * pi
    return x - pi


def _outside_mask(q, lower, upper):
    """Shift joints 4 and 6 of ``q`` (6,) by 2 pi where that brings them into range; the bits ``i + 1`` of the
    joints still outside."""
    i: cython.Py_ssize_t
    s: cython.Py_ssize_t
    mask: cython.int = 0
    for i in range(3, 6, 2):
        for s in range(2):
            shift = (2 * s - 1) * 2 * pi
            if not (lower[i] <= q[i] <= upper[i]) and lower[i] <= q[i] + shift <= upper[i]:
                q[i] += shift
    for i in range(6):
        if not (lower[i] - _RANGE_TOLERANCE <= q[i] <= upper[i] + _RANGE_TOLERANCE):
            mask |= 1 << (i + 1)
    return mask


def _outside_count(mask):
    count: cython.int = 0
    while mask:
        count += mask & 1
        mask >>= 1
    return count


def closed_form_inverse(p, R, q_ref, geometry, lower, upper, q_out):
    """Joint angles ``q_out`` (6,) [rad] that put frame 6 at ``p`` (3,) [m] with orientation ``R`` (3, 3), on the
    branch nearest ``q_ref`` (6,) (:func:`inverse_kinematics`).  ``geometry`` is ``[a2, a3, d4, d6]`` [m], ``lower``
    and ``upper`` the joint ranges [rad].  Returns 0 when the pose is reachable within the ranges, else the bits
    :data:`OUT_OF_REACH` and ``1 << j`` for each joint j (1..6) outside its range."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    c: cython.Py_ssize_t
    b: cython.Py_ssize_t
    q1s = cython.declare(cython.double[2])
    RA = cython.declare(cython.double[9])  # R_A, (i, j) at 3 i + j
    RW = cython.declare(cython.double[9])  # R_A^T R
    wrist = cython.declare(cython.double[6])  # two (q4, q5, q6)
    q = cython.declare(cython.double[6])
    a2, a3, d4, d6 = geometry[0], geometry[1], geometry[2], geometry[3]
    status: cython.int = 0
    x, y, z = p[0] - d6 * R[0, 2], p[1] - d6 * R[1, 2], p[2] - d6 * R[2, 2]
    candidates: cython.Py_ssize_t = 2
    if hypot(x, y) < _SHOULDER_SINGULAR:
        q1s[0], candidates = q_ref[0], 1
    else:  # reaching forward (r < 0) or back over the shoulder (r > 0)
        q1s[0], q1s[1] = atan2(-x, y), atan2(x, -y)
    L, phi = hypot(a3, d4), atan2(a3, d4)
    cos_gamma = (x * x + y * y + z * z - a2 * a2 - L * L) / (2 * a2 * L)
    if cos_gamma > 1.0 or cos_gamma < -1.0:
        status = _OUT_OF_REACH
        cos_gamma = 1.0 if cos_gamma > 1.0 else -1.0
    gamma = -acos(cos_gamma)  # q3 + phi < 0 within the joint range
    q3 = gamma - phi
    best_outside: cython.int = 7
    best_cost: cython.double = 0.0
    best_mask: cython.int = 0
    cost: cython.double
    mask: cython.int
    for c in range(candidates):
        q1 = q1s[c]
        s1, c1 = sin(q1), cos(q1)
        q2 = atan2(x * s1 - y * c1, z) - atan2(L * sin(gamma), a2 + L * cos(gamma))
        s23, c23 = sin(q2 + q3), cos(q2 + q3)
        # R_A = [x3, m, z4] (kinematics at q4..6 = 0)
        RA[0], RA[1], RA[2] = c23 * s1, c1, s23 * s1
        RA[3], RA[4], RA[5] = -c23 * c1, s1, -s23 * c1
        RA[6], RA[7], RA[8] = -s23, 0.0, c23
        for i in range(3):
            for j in range(3):
                RW[3 * i + j] = RA[i] * R[0, j] + RA[3 + i] * R[1, j] + RA[6 + i] * R[2, j]
        s5 = hypot(RW[2], RW[5])
        branches: cython.Py_ssize_t = 2
        if s5 < _WRIST_SINGULAR:
            branches = 1
            wrist[0], wrist[1], wrist[2] = q_ref[3], 0.0, atan2(RW[3], RW[0]) - q_ref[3]
        else:
            q4, q5, q6 = atan2(-RW[5], -RW[2]), atan2(s5, RW[8]), atan2(-RW[7], RW[6])
            wrist[0], wrist[1], wrist[2] = q4, q5, q6
            wrist[3], wrist[4], wrist[5] = q4 + pi, -q5, q6 + pi
        for b in range(branches):
            q[0], q[1], q[2] = q1, q2, q3
            q[3] = q_ref[3] + _angle_diff(wrist[3 * b], q_ref[3])
            q[4] = wrist[3 * b + 1]
            q[5] = q_ref[5] + _angle_diff(wrist[3 * b + 2], q_ref[5])
            mask = _outside_mask(q, lower, upper)
            outside = _outside_count(mask)
            cost = 0.0
            for i in range(6):
                d = _angle_diff(q[i], q_ref[i])
                cost += d * d
            if outside < best_outside or (outside == best_outside and cost < best_cost):
                best_outside, best_cost, best_mask = outside, cost, mask
                for i in range(6):
                    q_out[i] = q[i]
    return status | best_mask


def inverse_kinematics(
    p_m: np.ndarray, R: np.ndarray, q_reference: np.ndarray, robot: RobotTable = IRB2000
) -> IKSolution:
    """Joint angles that put frame 6 at position ``p_m`` [m] with orientation ``R``.

    ``q_reference`` [rad] selects among the solutions: joint 1 and the wrist
    angles are taken nearest to it (joints 4 and 6 modulo 2 pi).  When the pose
    is out of reach the returned configuration stretches the arm towards it and
    ``reachable`` is False.
    """
    p = np.ascontiguousarray(p_m, dtype=float)
    R = np.ascontiguousarray(R, dtype=float)
    q = np.empty(6)
    status = closed_form_inverse(
        p,
        R,
        np.ascontiguousarray(q_reference, dtype=float),
        geometry_of(robot),
        robot.lower_limits,
        robot.upper_limits,
        q,
    )
    reasons = []
    if status & OUT_OF_REACH:
        centre = p - robot.d6_m * R[:, 2]
        reasons.append(f"wrist centre {np.sqrt(centre @ centre):.3f} m from the shoulder is out of reach")
    outside = [j for j in range(1, 7) if status & (1 << j)]
    if len(outside) == 1:
        reasons.append(f"joint {outside[0]} outside its range")
    elif outside:
        reasons.append("joints " + ", ".join(map(str, outside)) + " outside their ranges")
    return IKSolution(q, not reasons, "; ".join(reasons))
