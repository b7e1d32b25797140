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

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

#: Joint kinds, as stored in :attr:`SerialChain.kinds`.
REVOLUTE = 0
PRISMATIC = 1


@njit(cache=True)
def _right_multiply(R, Q):
    """``R <- R Q`` for 3 x 3 ``R`` and the top-left 3 x 3 block of ``Q``, in place."""
    Rn = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            Rn[i, j] = R[i, 0] * Q[0, j] + R[i, 1] * Q[1, j] + R[i, 2] * Q[2, j]
    for i in range(3):
        for j in range(3):
            R[i, j] = Rn[i, j]


@njit(cache=True)
def _compose(R, t, X):
    """``(R, t) <- (R, t) X`` for the homogeneous matrix ``X`` (4, 4), in place."""
    for i in range(3):
        t[i] += R[i, 0] * X[0, 3] + R[i, 1] * X[1, 3] + R[i, 2] * X[2, 3]
    _right_multiply(R, X)


@njit(cache=True)
def _rotate_about(R, a, angle):
    """``R <- R Rot(a, angle)`` for the unit axis ``a`` (3,), by Rodrigues' formula, in place."""
    s, c = math.sin(angle), math.cos(angle)
    v = 1.0 - c
    Q = np.empty((3, 3))
    Q[0, 0] = c + a[0] * a[0] * v
    Q[0, 1] = a[0] * a[1] * v - a[2] * s
    Q[0, 2] = a[0] * a[2] * v + a[1] * s
    Q[1, 0] = a[1] * a[0] * v + a[2] * s
    Q[1, 1] = c + a[1] * a[1] * v
    Q[1, 2] = a[1] * a[2] * v - a[0] * s
    Q[2, 0] = a[2] * a[0] * v - a[1] * s
    Q[2, 1] = a[2] * a[1] * v + a[0] * s
    Q[2, 2] = c + a[2] * a[2] * v
    _right_multiply(R, Q)


@njit(cache=True)
def chain_pose_and_jacobian(q, kinds, fixed, axes, tip, p, R, J):
    """``p`` (3,), ``R`` (3, 3) and ``J`` (6, n) of the chain (``kinds`` (n,), ``fixed`` (n, 4, 4), ``axes``
    (n, 3), ``tip`` (4, 4)) at ``q`` (n,), written into the given arrays (see the module docstring)."""
    n = q.shape[0]
    t = np.zeros(3)
    for i in range(3):
        for j in range(3):
            R[i, j] = 1.0 if i == j else 0.0
    z = np.empty((n, 3))
    o = np.empty((n, 3))
    for k in range(n):
        _compose(R, t, fixed[k])
        for i in range(3):
            z[k, i] = R[i, 0] * axes[k, 0] + R[i, 1] * axes[k, 1] + R[i, 2] * axes[k, 2]
            o[k, i] = t[i]
        if kinds[k] == REVOLUTE:
            _rotate_about(R, axes[k], q[k])
        else:
            for i in range(3):
                t[i] += z[k, i] * q[k]
    _compose(R, t, tip)
    for i in range(3):
        p[i] = t[i]
    for k in range(n):
        if kinds[k] == REVOLUTE:
            dx, dy, dz = p[0] - o[k, 0], p[1] - o[k, 1], p[2] - o[k, 2]
            J[0, k] = z[k, 1] * dz - z[k, 2] * dy
            J[1, k] = z[k, 2] * dx - z[k, 0] * dz
            J[2, k] = z[k, 0] * dy - z[k, 1] * dx
            J[3, k], J[4, k], J[5, k] = z[k, 0], z[k, 1], z[k, 2]
        else:
            J[0, k], J[1, k], J[2, k] = z[k, 0], z[k, 1], z[k, 2]
            J[3, k] = J[4, k] = J[5, k] = 0.0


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
        # the compiled functions take C-contiguous arrays of fixed dtypes: any other layout (Drake's 4 x 4
        # matrices are column-major) would be a type of its own, and the whole loop would compile again for it
        for name, dtype in (("kinds", np.int64), ("fixed", np.float64), ("axes", np.float64), ("tip", np.float64)):
            object.__setattr__(self, name, np.ascontiguousarray(getattr(self, name), dtype=dtype))

    @property
    def num_joints(self) -> int:
        return len(self.kinds)

    def pose_and_jacobian(self, q_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``p`` (3,) [m], ``R`` (3, 3) and ``J`` (6, n) ``[linear; angular]`` of the end effector, base frame."""
        p, R, J = np.empty(3), np.empty((3, 3)), np.empty((6, self.num_joints))
        chain_pose_and_jacobian(np.asarray(q_rad, dtype=float), self.kinds, self.fixed, self.axes, self.tip, p, R, J)
        return p, R, J
