"""Weighted DLS for the wrist singularity (paper eqs. 18-24, ``docs/method.md`` section 5).

At the wrist singularity of a spherical wrist the angular velocity the wrist
cannot produce is along ``n = z_a x z_b``, the normal to the axes of the two
wrist joints that align with it (joints 4 and 5 of the IRb 2000; the joint
axes are the angular rows of their Jacobian columns).  The task is weighted by
``W = blockdiag(I_3, I_3 - (1 - w) n n^T)`` (eq. 23), which scales that one
component by ``w`` (eq. 24).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def wrist_weight(sigma_hat, epsilon, w_min):
    """``w`` of eq. 24: 1 for ``sigma_hat >= epsilon``, else ``w_min + (1 - w_min) (sigma_hat / epsilon)^2``."""
    if sigma_hat >= epsilon:
        return 1.0
    return w_min + (1.0 - w_min) * (sigma_hat / epsilon) ** 2


@njit(cache=True)
def wrist_normal(J, joint_a, joint_b, n):
    """``n = z_a x z_b`` from the angular rows (3-5) of Jacobian columns ``joint_a``, ``joint_b``, into ``n`` (3,)."""
    ax, ay, az = J[3, joint_a], J[4, joint_a], J[5, joint_a]
    bx, by, bz = J[3, joint_b], J[4, joint_b], J[5, joint_b]
    n[0] = ay * bz - az * by
    n[1] = az * bx - ax * bz
    n[2] = ax * by - ay * bx


@njit(cache=True)
def weight_rows(n, w, X):
    """``X <- W X`` for the W of eq. 23, without forming W: X (6,) or (6, k), in place.

    Only the angular rows change: ``X[3:] - (1 - w) n (n^T X[3:])``.
    """
    shrink = 1.0 - w
    if X.ndim == 1:
        t = shrink * (n[0] * X[3] + n[1] * X[4] + n[2] * X[5])
        X[3] -= t * n[0]
        X[4] -= t * n[1]
        X[5] -= t * n[2]
        return
    for j in range(X.shape[1]):
        t = shrink * (n[0] * X[3, j] + n[1] * X[4, j] + n[2] * X[5, j])
        X[3, j] -= t * n[0]
        X[4, j] -= t * n[1]
        X[5, j] -= t * n[2]


@njit(cache=True)
def weighted_jacobian(J, w, joint_a, joint_b, out):
    """``out = W J`` (eq. 23) with the wrist normal of ``J`` itself and the weight ``w``."""
    normal = np.empty(3)
    wrist_normal(J, joint_a, joint_b, normal)
    out[:, :] = J
    weight_rows(normal, w, out)


def weighted_jacobians(J: np.ndarray, w, wrist_joints: tuple[int, int] = (3, 4)) -> np.ndarray:
    """:func:`weighted_jacobian` over leading (batch) dimensions: ``J`` (..., 6, n), ``w`` (...)."""
    J = np.asarray(J, dtype=float)
    lead = J.shape[:-2]
    flat = np.ascontiguousarray(J.reshape(-1, *J.shape[-2:]))
    weights = np.broadcast_to(np.asarray(w, dtype=float), lead).ravel()
    out = np.empty_like(flat)
    _weighted_batch(flat, np.ascontiguousarray(weights), wrist_joints[0], wrist_joints[1], out)
    return out.reshape(J.shape)


@njit(cache=True)
def _weighted_batch(J, w, joint_a, joint_b, out):
    for k in range(J.shape[0]):
        weighted_jacobian(J[k], w[k], joint_a, joint_b, out[k])
