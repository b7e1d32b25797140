"""Closed-form forward kinematics and geometric Jacobian of the IRb 2000.

Hand-derived from the modified-DH table in :mod:`irb_drake.robot`
(``shared/paper-notes.md`` section 1).  With ``s23 = sin(q2 + q3)`` etc.:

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


def _vec(x, y, z) -> np.ndarray:
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return _vec(ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx)


def kinematics(q: np.ndarray, robot: RobotTable = IRB2000) -> Kinematics:
    """Pose, Jacobian and wrist axes of frame 6 at joint angles ``q`` [rad].

    Parameters
    ----------
    q : array_like, shape (..., 6)
        Joint angles [rad], joints 1..6 at indices 0..5.
    robot : RobotTable
        Link lengths a2, a3, d4, d6 are read from it; the joint axes' layout
        (alpha and theta offsets) is the IRb 2000's and is built into the formulas.
    """
    q = np.asarray(q, dtype=float)
    s = np.sin(q)
    c = np.cos(q)
    s1, s2, s4, s5, s6 = s[..., 0], s[..., 1], s[..., 3], s[..., 4], s[..., 5]
    c1, c2, c4, c5, c6 = c[..., 0], c[..., 1], c[..., 3], c[..., 4], c[..., 5]
    q23 = q[..., 1] + q[..., 2]
    s23 = np.sin(q23)
    c23 = np.cos(q23)
    zero = np.zeros_like(s1)
    a2, a3, d4, d6 = robot.a2_m, robot.a3_m, robot.d4_m, robot.d6_m

    m = _vec(c1, s1, zero)  # axis of joints 2 and 3
    x3 = _vec(c23 * s1, -c23 * c1, -s23)
    z4 = _vec(s23 * s1, -s23 * c1, c23)
    z5 = s4[..., None] * x3 - c4[..., None] * m

    r = a2 * s2 + a3 * c23 + d4 * s23  # signed reach of the wrist centre
    h = a2 * c2 - a3 * s23 + d4 * c23  # height of the wrist centre
    p_wc = _vec(r * s1, -r * c1, h)
    p_elbow = a2 * _vec(s2 * s1, -s2 * c1, c2)

    # R_W = RotZ(q4) RotY(-q5) RotZ(q6), written out column by column.
    R_W = np.stack(
        [
            _vec(c4 * c5 * c6 - s4 * s6, s4 * c5 * c6 + c4 * s6, s5 * c6),
            _vec(-c4 * c5 * s6 - s4 * c6, -s4 * c5 * s6 + c4 * c6, -s5 * s6),
            _vec(-c4 * s5, -s4 * s5, c5),
        ],
        axis=-1,
    )
    R_A = np.stack([x3, m, z4], axis=-1)
    R = R_A @ R_W
    approach = R[..., :, 2]
    p = p_wc + d6 * approach

    e_z = np.broadcast_to(np.array([0.0, 0.0, 1.0]), m.shape)
    wrist_arm = p - p_wc  # = d6 * approach
    linear = np.stack(
        [
            _cross(e_z, p),
            _cross(m, p),
            _cross(m, p - p_elbow),
            _cross(z4, wrist_arm),
            _cross(z5, wrist_arm),
            np.zeros_like(p),
        ],
        axis=-1,
    )
    angular = np.stack([e_z, m, m, z4, z5, approach], axis=-1)
    J = np.concatenate([linear, angular], axis=-2)
    return Kinematics(p_m=p, R=R, J=J, z4=z4, z5=z5, p_wc_m=p_wc)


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


def elbow_singularity_function(q3_rad: np.ndarray, robot: RobotTable = IRB2000) -> np.ndarray:
    """``a3 c3 + d4 s3`` [m]; zero when the elbow is stretched out (paper, section II)."""
    q3_rad = np.asarray(q3_rad, dtype=float)
    return robot.a3_m * np.cos(q3_rad) + robot.d4_m * np.sin(q3_rad)


def elbow_singular_q3(robot: RobotTable = IRB2000) -> np.ndarray:
    """The two values of q3 in (-pi, pi] at which the elbow is singular [rad]."""
    root = np.arctan2(-robot.a3_m, robot.d4_m)
    return np.array([root, root + np.pi if root <= 0 else root - np.pi])
