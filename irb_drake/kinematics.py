"""Closed-form forward kinematics and geometric Jacobian of the IRb 2000.

Hand-derived from the modified-DH table in :mod:`irb_drake.robot`
(``docs/method.md`` section 1).  With ``s23 = sin(q2 + q3)`` etc.:

* ``m = (c1, s1, 0)`` is the common axis of joints 2 and 3, and
  ``u = (s1, -c1, 0)`` the horizontal direction in which the arm reaches;
* the wrist centre is ``p_wc = r u + h e_z`` with the signed reach
  ``r = a2 s2 + a3 c23 + d4 s23`` and height ``h = a2 c2 - a3 s23 + d4 c23``;
* the arm frame ``R_A = [x3, m, z4]`` with ``x3 = c23 u - s23 e_z`` and the
  forearm (joint 4) axis ``z4 = s23 u + c23 e_z``;
* the spherical wrist adds ``R_W = RotZ(q4) RotY(-q5) RotZ(q6)``, so the
  end-effector orientation is ``R = R_A R_W`` and the flange point is
  ``p = p_wc + d6 a`` with ``a`` the approach (third) column of ``R``;
* the joint 5 axis is ``z5 = s4 x3 - c4 m``.

The geometric Jacobian of frame 6 stacks linear velocity of its origin over
angular velocity, both in the base frame (paper eq. 1):
``J_i = [z_i x (p - o_i); z_i]`` with ``o_1 = o_2 = 0`` (shoulder),
``o_3 = a2 (s2 u + c2 e_z)`` (elbow) and ``o_4 = o_5 = p_wc``.

All functions take ``q`` of shape ``(..., 6)`` [rad] and broadcast over the
leading dimensions, so the same code serves one controller cycle and a batch of
thousands of trajectories.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .robot import IRB2000, RobotTable


class Kinematics(NamedTuple):
    """Everything one control cycle needs at a configuration (base frame, SI units)."""

    p_m: np.ndarray  # (..., 3) position of frame 6's origin (flange point) [m]
    R: np.ndarray  # (..., 3, 3) orientation of frame 6, columns n, s, a
    J: np.ndarray  # (..., 6, 6) geometric Jacobian, [linear; angular]
    z4: np.ndarray  # (..., 3) unit axis of joint 4
    z5: np.ndarray  # (..., 3) unit axis of joint 5
    p_wc_m: np.ndarray  # (..., 3) wrist centre [m]


def _assemble(entries, list_ndim: int) -> np.ndarray:
    """Nested lists of equally shaped entries -> array with the list axes last."""
    a = np.array(entries, dtype=float)
    if a.ndim == list_ndim:
        return a
    return np.moveaxis(a, tuple(range(list_ndim)), tuple(range(-list_ndim, 0)))


def _components(x: np.ndarray):
    """Iterate over the last axis: scalars for one vector, arrays for a batch."""
    return x.T if x.ndim <= 2 else np.moveaxis(x, -1, 0)


def _cross(ax, ay, az, bx, by, bz) -> tuple:
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


def kinematics(q: np.ndarray, robot: RobotTable = IRB2000) -> Kinematics:
    """Pose, Jacobian and wrist axes of frame 6 at joint angles ``q`` [rad].

    Parameters
    ----------
    q : array_like, shape (..., 6)
        Joint angles [rad], joints 1..6 at indices 0..5.
    robot : RobotTable
        Link lengths a2, a3, d4, d6 are read from it; the joint axes' layout
        (alpha and theta offsets) is the IRb 2000's and is built into the formulas.

    The products are written out component by component (one control cycle
    is a few hundred scalar operations), and the same lines evaluate a whole
    batch when ``q`` has leading dimensions.
    """
    q = np.asarray(q, dtype=float)
    _, q2, q3, _, _, _ = _components(q)
    s1, s2, _, s4, s5, s6 = _components(np.sin(q))
    c1, c2, _, c4, c5, c6 = _components(np.cos(q))
    s23, c23 = np.sin(q2 + q3), np.cos(q2 + q3)
    zero = 0.0 * s1
    one = zero + 1.0
    a2, a3, d4, d6 = robot.a2_m, robot.a3_m, robot.d4_m, robot.d6_m

    mx, my, mz = c1, s1, zero  # axis of joints 2 and 3
    x3x, x3y, x3z = c23 * s1, -c23 * c1, -s23
    z4x, z4y, z4z = s23 * s1, -s23 * c1, c23  # axis of joint 4 (the forearm)
    z5x, z5y, z5z = s4 * x3x - c4 * mx, s4 * x3y - c4 * my, s4 * x3z  # axis of joint 5

    r = a2 * s2 + a3 * c23 + d4 * s23  # signed reach of the wrist centre
    h = a2 * c2 - a3 * s23 + d4 * c23  # height of the wrist centre
    wx, wy, wz = r * s1, -r * c1, h
    ex, ey, ez = a2 * s2 * s1, -a2 * s2 * c1, a2 * c2  # elbow

    # R_W = RotZ(q4) RotY(-q5) RotZ(q6), entry (i, j) as w[i][j].
    w = (
        (c4 * c5 * c6 - s4 * s6, -c4 * c5 * s6 - s4 * c6, -c4 * s5),
        (s4 * c5 * c6 + c4 * s6, -s4 * c5 * s6 + c4 * c6, -s4 * s5),
        (s5 * c6, -s5 * s6, c5),
    )
    # R = R_A R_W with R_A = [x3, m, z4].
    arm = ((x3x, mx, z4x), (x3y, my, z4y), (x3z, mz, z4z))
    R = [[arm[i][0] * w[0][j] + arm[i][1] * w[1][j] + arm[i][2] * w[2][j] for j in range(3)] for i in range(3)]
    ax, ay, az = R[0][2], R[1][2], R[2][2]  # approach
    dx, dy, dz = d6 * ax, d6 * ay, d6 * az  # wrist centre to flange
    px, py, pz = wx + dx, wy + dy, wz + dz

    # Linear rows: z_i x (p - o_i), with o_1 = o_2 = 0, o_3 the elbow, o_4 = o_5 = p_wc.
    col1 = (-py, px, zero)
    col2 = _cross(mx, my, mz, px, py, pz)
    col3 = _cross(mx, my, mz, px - ex, py - ey, pz - ez)
    col4 = _cross(z4x, z4y, z4z, dx, dy, dz)
    col5 = _cross(z5x, z5y, z5z, dx, dy, dz)
    J = [
        [col1[0], col2[0], col3[0], col4[0], col5[0], zero],
        [col1[1], col2[1], col3[1], col4[1], col5[1], zero],
        [col1[2], col2[2], col3[2], col4[2], col5[2], zero],
        [zero, mx, mx, z4x, z5x, ax],
        [zero, my, my, z4y, z5y, ay],
        [one, mz, mz, z4z, z5z, az],
    ]
    J = _assemble(J, 2)
    return Kinematics(
        p_m=_assemble([px, py, pz], 1),
        R=_assemble(R, 2),
        J=J,
        z4=J[..., 3:, 3],
        z5=J[..., 3:, 4],
        p_wc_m=_assemble([wx, wy, wz], 1),
    )


def forward_kinematics(q: np.ndarray, robot: RobotTable = IRB2000) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and rotation matrix of frame 6 at ``q`` [rad]."""
    k = kinematics(q, robot)
    return k.p_m, k.R


def jacobian(q: np.ndarray, robot: RobotTable = IRB2000) -> np.ndarray:
    """Geometric Jacobian of frame 6, shape (..., 6, 6), rows [linear; angular]."""
    return kinematics(q, robot).J


def wrist_centre(q: np.ndarray, robot: RobotTable = IRB2000) -> np.ndarray:
    """Wrist centre position [m] (intersection of the axes of joints 4, 5, 6)."""
    return kinematics(q, robot).p_wc_m


def shoulder_singularity_function(q: np.ndarray, robot: RobotTable = IRB2000) -> np.ndarray:
    """``a2 s2 + a3 c23 + d4 s23`` [m] (paper eq. 2).

    Its magnitude is the distance of the wrist centre from the joint 1 axis;
    zero at the shoulder singularity.
    """
    q = np.asarray(q, dtype=float)
    q23 = q[..., 1] + q[..., 2]
    return robot.a2_m * np.sin(q[..., 1]) + robot.a3_m * np.cos(q23) + robot.d4_m * np.sin(q23)


def shoulder_singular_q2(q3_rad: float, robot: RobotTable = IRB2000) -> float | None:
    """q2 within its range that puts the wrist centre on the joint 1 axis for this q3 [rad], or None.

    The root of :func:`shoulder_singularity_function` in q2, by bisection to machine precision.
    """
    lo, hi = robot.q_min_rad[1], robot.q_max_rad[1]

    def f(q2: float) -> float:
        return float(shoulder_singularity_function(np.array([0.0, q2, q3_rad, 0.0, 0.0, 0.0]), robot))

    if f(lo) * f(hi) > 0:
        return None
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(lo) * f(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def elbow_singularity_function(q3_rad: np.ndarray, robot: RobotTable = IRB2000) -> np.ndarray:
    """``a3 c3 + d4 s3`` [m]; zero when the elbow is stretched out (paper, section II)."""
    q3_rad = np.asarray(q3_rad, dtype=float)
    return robot.a3_m * np.cos(q3_rad) + robot.d4_m * np.sin(q3_rad)


def elbow_singular_q3(robot: RobotTable = IRB2000) -> np.ndarray:
    """The two values of q3 in (-pi, pi] at which the elbow is singular [rad]."""
    root = np.arctan2(-robot.a3_m, robot.d4_m)
    return np.array([root, root + np.pi if root <= 0 else root - np.pi])
