"""Pose and Jacobian of any serial chain of revolute and prismatic joints, compiled.

A chain is read once from a MultibodyPlant
(:meth:`irb_drake.model.plant_kinematics.PlantKinematics`): for each controlled
joint ``i`` in order, the fixed transform ``X_{M(i-1) F(i)}`` from the previous
joint's child frame (the base frame ``A`` for the first) to this joint's parent
frame, and its axis ``a_i`` in ``F(i)``; last, ``X_{M(n) E}`` to the end-effector
frame.  A joint moves its child frame as Drake's joints do, ``X_FM = Rot(a, q)``
(revolute, Rodrigues' formula) or ``Trans(a q)`` (prismatic), so

``X_AE(q) = X_{A F1} X_FM1(q1) X_{M1 F2} ... X_FMn(qn) X_{Mn E}``.

The geometric Jacobian of ``E``'s origin in ``A`` is ``[z_i x (p - o_i); z_i]``
for a revolute joint and ``[z_i; 0]`` for a prismatic one, ``z_i`` its axis and
``o_i`` its frame's origin, both in ``A`` (rows ``[linear; angular]``, as the
law takes them).
"""

from __future__ import annotations

from dataclasses import dataclass

import cython
import numpy as np
from cython.cimports.irb_drake.libm import cos, sin

#: Joint kinds, as stored in :attr:`SerialChain.kinds`.
REVOLUTE = 0
PRISMATIC = 1
_REVOLUTE = cython.declare(cython.longlong, REVOLUTE)  # the same value, as a C constant of the compiled chain


def _right_multiply(R, Q):
    """``R <- R Q`` for 3 x 3 ``R`` and ``Q`` (row-major, 9 entries), in place."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    Rn = cython.declare(cython.double[9])
    for i in range(3):
        for j in range(3):
            Rn[3 * i + j] = R[i, 0] * Q[j] + R[i, 1] * Q[3 + j] + R[i, 2] * Q[6 + j]
    for i in range(3):
        for j in range(3):
            R[i, j] = Rn[3 * i + j]


def _compose(R, t, X):
    """``(R, t) <- (R, t) X`` for the homogeneous matrix ``X`` (4, 4), in place."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    Q = cython.declare(cython.double[9])
    for i in range(3):
        t[i] += R[i, 0] * X[0, 3] + R[i, 1] * X[1, 3] + R[i, 2] * X[2, 3]
    for i in range(3):
        for j in range(3):
            Q[3 * i + j] = X[i, j]
    _right_multiply(R, Q)


def _rotate_about(R, a, angle):
    """``R <- R Rot(a, angle)`` for the unit axis ``a`` (3,), by Rodrigues' formula, in place."""
    s, c = sin(angle), cos(angle)
    v = 1.0 - c
    Q = cython.declare(cython.double[9])
    Q[0] = c + a[0] * a[0] * v
    Q[1] = a[0] * a[1] * v - a[2] * s
    Q[2] = a[0] * a[2] * v + a[1] * s
    Q[3] = a[1] * a[0] * v + a[2] * s
    Q[4] = c + a[1] * a[1] * v
    Q[5] = a[1] * a[2] * v - a[0] * s
    Q[6] = a[2] * a[0] * v - a[1] * s
    Q[7] = a[2] * a[1] * v + a[0] * s
    Q[8] = c + a[2] * a[2] * v
    _right_multiply(R, Q)


def chain_pose_and_jacobian(q, kinds, fixed, axes, tip, p, R, J, z, o):
    """``p`` (3,), ``R`` (3, 3) and ``J`` (6, n) of the chain (``kinds`` (n,), ``fixed`` (n, 4, 4), ``axes``
    (n, 3), ``tip`` (4, 4)) at ``q`` (n,), written into the given arrays (see the module docstring).

    ``z`` and ``o`` (n, 3) are work space: they are left holding the joint axes and origins in the base frame.
    """
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    k: cython.Py_ssize_t
    t = cython.declare(cython.double[3])
    n = q.shape[0]
    for i in range(3):
        t[i] = 0.0
        for j in range(3):
            R[i, j] = 1.0 if i == j else 0.0
    for k in range(n):
        _compose(R, t, fixed[k])
        for i in range(3):
            z[k, i] = R[i, 0] * axes[k, 0] + R[i, 1] * axes[k, 1] + R[i, 2] * axes[k, 2]
            o[k, i] = t[i]
        if kinds[k] == _REVOLUTE:
            _rotate_about(R, axes[k], q[k])
        else:
            for i in range(3):
                t[i] += z[k, i] * q[k]
    _compose(R, t, tip)
    for i in range(3):
        p[i] = t[i]
    for k in range(n):
        if kinds[k] == _REVOLUTE:
            dx, dy, dz = p[0] - o[k, 0], p[1] - o[k, 1], p[2] - o[k, 2]
            J[0, k] = z[k, 1] * dz - z[k, 2] * dy
            J[1, k] = z[k, 2] * dx - z[k, 0] * dz
            J[2, k] = z[k, 0] * dy - z[k, 1] * dx
            J[3, k], J[4, k], J[5, k] = z[k, 0], z[k, 1], z[k, 2]
        else:
            J[0, k], J[1, k], J[2, k] = z[k, 0], z[k, 1], z[k, 2]
            J[3, k] = 0.0
            J[4, k] = 0.0
            J[5, k] = 0.0


@dataclass(frozen=True)
class SerialChain:
    """A serial chain of revolute and prismatic joints, as :func:`chain_pose_and_jacobian` takes it."""

    kinds: np.ndarray
    """(n,) :data:`REVOLUTE` or :data:`PRISMATIC`."""
    fixed: np.ndarray
    """(n, 4, 4) ``X_{M(i-1) F(i)}``: the base frame, or the previous joint's child frame, to joint i's parent
    frame [m]."""
    axes: np.ndarray
    """(n, 3) each joint's unit axis in its parent frame."""
    tip: np.ndarray
    """(4, 4) ``X_{M(n) E}``: the last joint's child frame to the end-effector frame [m]."""

    def __post_init__(self):
        # own, contiguous copies of fixed dtypes: the compiled functions take int64 kinds and float64 arrays
        for name, dtype in (("kinds", np.int64), ("fixed", np.float64), ("axes", np.float64), ("tip", np.float64)):
            object.__setattr__(self, name, np.ascontiguousarray(getattr(self, name), dtype=dtype))

    @property
    def num_joints(self) -> int:
        return len(self.kinds)

    def pose_and_jacobian(self, q_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``p`` (3,) [m], ``R`` (3, 3) and ``J`` (6, n) ``[linear; angular]`` of the end effector, base frame."""
        n = self.num_joints
        p, R, J = np.empty(3), np.empty((3, 3)), np.empty((6, n))
        q = np.asarray(q_rad, dtype=float)
        chain_pose_and_jacobian(
            q, self.kinds, self.fixed, self.axes, self.tip, p, R, J, np.empty((n, 3)), np.empty((n, 3))
        )
        return p, R, J
