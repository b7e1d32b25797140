"""Closed-form forward kinematics and geometric Jacobian of the IRb 2000.

Hand-derived from the modified-DH table in :mod:`irb_drake.model.robot`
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

One compiled function, :func:`closed_form_kinematics`, evaluates them for one
configuration; :func:`kinematics` maps it over a batch, and
:class:`ClosedFormKinematics` presents it to the controller as a
:class:`KinematicModel`.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import cython
import numpy as np
from cython.cimports.irb_drake.libm import atan2, cos, hypot, pi, sin

from irb_drake.model.robot import IRB2000, RobotTable

_NAN = cython.declare(cython.double, np.nan)


class Kinematics(NamedTuple):
    """Pose, Jacobian and wrist of frame 6 at a configuration (base frame, SI units)."""

    p_m: np.ndarray  # (..., 3) position of frame 6's origin (flange point) [m]
    R: np.ndarray  # (..., 3, 3) orientation of frame 6, columns n, s, a
    J: np.ndarray  # (..., 6, 6) geometric Jacobian, [linear; angular]
    z4: np.ndarray  # (..., 3) unit axis of joint 4
    z5: np.ndarray  # (..., 3) unit axis of joint 5
    p_wc_m: np.ndarray  # (..., 3) wrist centre [m]


def closed_form_kinematics(q, geometry, p, R, J, p_wc):
    """Pose ``p`` (3,), ``R`` (3, 3), Jacobian ``J`` (6, 6) and wrist centre ``p_wc`` (3,) at ``q`` (6,) [rad].

    ``geometry`` is ``[a2, a3, d4, d6]`` [m] (:func:`geometry_of`); the formulas are those of the module
    docstring, written out component by component.
    """
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    m = cython.declare(cython.double[3])  # axis of joints 2 and 3
    x3 = cython.declare(cython.double[3])
    z4 = cython.declare(cython.double[3])  # axis of joint 4 (the forearm)
    z5 = cython.declare(cython.double[3])  # axis of joint 5
    elbow = cython.declare(cython.double[3])
    d = cython.declare(cython.double[3])  # wrist centre to flange
    w = cython.declare(cython.double[9])  # R_W, entry (i, j) at 3 i + j
    A = cython.declare(cython.double[18])  # joint axes z_i, (i, k) at 3 i + k
    B = cython.declare(cython.double[18])  # lever arms p - o_i, (i, k) at 3 i + k
    a2, a3, d4, d6 = geometry[0], geometry[1], geometry[2], geometry[3]
    s1, c1 = sin(q[0]), cos(q[0])
    s2, c2 = sin(q[1]), cos(q[1])
    s23, c23 = sin(q[1] + q[2]), cos(q[1] + q[2])
    s4, c4 = sin(q[3]), cos(q[3])
    s5, c5 = sin(q[4]), cos(q[4])
    s6, c6 = sin(q[5]), cos(q[5])
    m[0], m[1], m[2] = c1, s1, 0.0
    x3[0], x3[1], x3[2] = c23 * s1, -c23 * c1, -s23
    z4[0], z4[1], z4[2] = s23 * s1, -s23 * c1, c23
    z5[0], z5[1], z5[2] = s4 * x3[0] - c4 * m[0], s4 * x3[1] - c4 * m[1], s4 * x3[2]
    r = a2 * s2 + a3 * c23 + d4 * s23  # signed reach of the wrist centre
    h = a2 * c2 - a3 * s23 + d4 * c23  # height of the wrist centre
    p_wc[0], p_wc[1], p_wc[2] = r * s1, -r * c1, h
    elbow[0], elbow[1], elbow[2] = a2 * s2 * s1, -a2 * s2 * c1, a2 * c2
    # R_W = RotZ(q4) RotY(-q5) RotZ(q6); R = R_A R_W with R_A = [x3, m, z4]
    w[0], w[1], w[2] = c4 * c5 * c6 - s4 * s6, -c4 * c5 * s6 - s4 * c6, -c4 * s5
    w[3], w[4], w[5] = s4 * c5 * c6 + c4 * s6, -s4 * c5 * s6 + c4 * c6, -s4 * s5
    w[6], w[7], w[8] = s5 * c6, -s5 * s6, c5
    for i in range(3):
        for j in range(3):
            R[i, j] = x3[i] * w[j] + m[i] * w[3 + j] + z4[i] * w[6 + j]
    for i in range(3):
        d[i] = d6 * R[i, 2]
        p[i] = p_wc[i] + d[i]
    # columns [z_i x (p - o_i); z_i]: o_1 = o_2 = 0, o_3 the elbow, o_4 = o_5 = p_wc, o_6 = p
    for i in range(3):
        A[i], A[3 + i], A[6 + i], A[9 + i], A[12 + i], A[15 + i] = 0.0, m[i], m[i], z4[i], z5[i], R[i, 2]
        B[i], B[3 + i], B[6 + i], B[9 + i], B[12 + i], B[15 + i] = p[i], p[i], p[i] - elbow[i], d[i], d[i], 0.0
    A[2] = 1.0
    for j in range(6):
        J[0, j] = A[3 * j + 1] * B[3 * j + 2] - A[3 * j + 2] * B[3 * j + 1]
        J[1, j] = A[3 * j + 2] * B[3 * j] - A[3 * j] * B[3 * j + 2]
        J[2, j] = A[3 * j] * B[3 * j + 1] - A[3 * j + 1] * B[3 * j]
        J[3, j], J[4, j], J[5, j] = A[3 * j], A[3 * j + 1], A[3 * j + 2]


def _closed_form_batch(q, geometry, p, R, J, p_wc):
    k: cython.Py_ssize_t
    for k in range(q.shape[0]):
        closed_form_kinematics(q[k], geometry, p[k], R[k], J[k], p_wc[k])


def geometry_of(robot: RobotTable) -> np.ndarray:
    """``[a2, a3, d4, d6]`` [m], the link lengths :func:`closed_form_kinematics` reads."""
    return np.array([robot.a2_m, robot.a3_m, robot.d4_m, robot.d6_m])


def kinematics(q: np.ndarray, robot: RobotTable = IRB2000) -> Kinematics:
    """Pose, Jacobian and wrist axes of frame 6 at joint angles ``q`` [rad], shape (..., 6).

    The link lengths a2, a3, d4, d6 are read from ``robot``; the joint axes' layout (alpha and
    theta offsets) is the IRb 2000's and is built into the formulas.  Leading dimensions are a
    batch: one compiled call of :func:`closed_form_kinematics` per configuration.
    """
    q = np.asarray(q, dtype=float)
    flat = np.ascontiguousarray(q.reshape(-1, 6))
    count = flat.shape[0]
    p, R, J, p_wc = np.empty((count, 3)), np.empty((count, 3, 3)), np.empty((count, 6, 6)), np.empty((count, 3))
    _closed_form_batch(flat, geometry_of(robot), p, R, J, p_wc)
    lead = q.shape[:-1]
    J = J.reshape(*lead, 6, 6)
    return Kinematics(
        p_m=p.reshape(*lead, 3),
        R=R.reshape(*lead, 3, 3),
        J=J,
        z4=J[..., 3:, 3],
        z5=J[..., 3:, 4],
        p_wc_m=p_wc.reshape(*lead, 3),
    )


class KinematicModel(Protocol):
    """What the controller needs of an arm: its limits, its wrist, and pose and Jacobian at ``q``.

    The law (:mod:`irb_drake.control`) receives the results, never the table behind them.
    """

    name: str
    num_joints: int
    lower_limits_rad: np.ndarray
    upper_limits_rad: np.ndarray
    speed_limits_rad_s: np.ndarray
    wrist_joints: tuple[int, int]
    """0-based indices of the two joints whose axes span the wrist normal of eq. 23."""

    def pose_and_jacobian(self, q_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``p`` (3,) [m], ``R`` (3, 3) and ``J`` (6, n) of the end-effector frame at ``q`` (n,)."""
        ...


class ClosedFormKinematics:
    """The IRb 2000's closed-form kinematics as a :class:`KinematicModel`."""

    def __init__(self, robot: RobotTable = IRB2000):
        self.robot = robot
        self.name = robot.name
        self.num_joints = len(robot.dh)
        self.lower_limits_rad = robot.lower_limits
        self.upper_limits_rad = robot.upper_limits
        self.speed_limits_rad_s = robot.speed_limits
        self.wrist_joints = (3, 4)
        self.geometry = geometry_of(robot)

    def pose_and_jacobian(self, q_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p, R, J, p_wc = np.empty(3), np.empty((3, 3)), np.empty((6, 6)), np.empty(3)
        closed_form_kinematics(np.array(q_rad, dtype=float), self.geometry, p, R, J, p_wc)
        return p, R, J


#: The paper's robot.
IRB2000_KINEMATICS = ClosedFormKinematics(IRB2000)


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


def shoulder_singular_angle(q3_rad, geometry, q2_min_rad, q2_max_rad):
    """q2 in ``[q2_min_rad, q2_max_rad]`` that puts the wrist centre on the joint 1 axis for this q3 [rad], or NaN
    where neither root lies in it; ``geometry`` as :func:`closed_form_kinematics` reads it
    (:func:`shoulder_singular_q2`)."""
    a2, a3, d4 = geometry[0], geometry[1], geometry[2]
    L, phi = hypot(a3, d4), atan2(a3, d4)
    root = atan2(-L * sin(q3_rad + phi), a2 + L * cos(q3_rad + phi))
    if q2_min_rad <= root <= q2_max_rad:
        return root
    other = root - pi if root > 0 else root + pi
    if q2_min_rad <= other <= q2_max_rad:
        return other
    return _NAN


def shoulder_singular_q2(q3_rad: float, robot: RobotTable = IRB2000) -> float | None:
    """q2 within its range that puts the wrist centre on the joint 1 axis for this q3 [rad], or None.

    The root of :func:`shoulder_singularity_function` in q2, in closed form: with
    ``a3 c23 + d4 s23 = L sin(q2 + q3 + phi)``, ``L = hypot(a3, d4)``, ``phi = atan2(a3, d4)``,
    the function is ``s2 (a2 + L cos(q3 + phi)) + c2 L sin(q3 + phi)``, zero at
    ``q2 = atan2(-L sin(q3 + phi), a2 + L cos(q3 + phi))`` and that angle plus pi
    (:func:`shoulder_singular_angle`, compiled).
    """
    q2 = shoulder_singular_angle(float(q3_rad), geometry_of(robot), robot.q_min_rad[1], robot.q_max_rad[1])
    return None if np.isnan(q2) else q2


def elbow_singularity_function(q3_rad: np.ndarray, robot: RobotTable = IRB2000) -> np.ndarray:
    """``a3 c3 + d4 s3`` [m]; zero when the elbow is stretched out (paper, section II)."""
    q3_rad = np.asarray(q3_rad, dtype=float)
    return robot.a3_m * np.cos(q3_rad) + robot.d4_m * np.sin(q3_rad)


def elbow_singular_q3(robot: RobotTable = IRB2000) -> np.ndarray:
    """The two values of q3 in (-pi, pi] at which the elbow is singular [rad]."""
    root = np.arctan2(-robot.a3_m, robot.d4_m)
    return np.array([root, root + np.pi if root <= 0 else root - np.pi])
