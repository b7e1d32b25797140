"""Weighted DLS (eqs. 18-24, ``docs/method.md`` sections 5 and 8): ``W = I - (1 - w) d d^T`` along a direction d.

The task is weighted along one direction ``d`` of the six-dimensional task space,
scaling that one component by ``w`` (eq. 24); ``ik.weighting`` chooses ``d``:

* ``"wrist"`` (eq. 23): at the wrist singularity of a spherical wrist the angular
  velocity the wrist cannot produce is along ``n = z_a x z_b``, the normal to the
  axes of two wrist joints (joints 4 and 5 of the IRb 2000; the joint axes are the
  angular rows of their Jacobian columns), so ``d = [0; n]`` and
  ``W = blockdiag(I_3, I_3 - (1 - w) n n^T)``;
* ``"singular_direction"``, for any arm: ``d = u6``, the estimated output singular
  direction of the smallest singular value, ``u6 = J v6_hat / ||J v6_hat||`` in the
  joint-space form and the estimated ``u6_hat`` itself in the task-space form;
* ``"none"``: ``W = I``.
"""

from __future__ import annotations

import cython
import numpy as np
from cython.cimports.irb_drake.control import layout as L
from cython.cimports.irb_drake.control.linalg import copy_into
from cython.cimports.irb_drake.libm import isfinite, sqrt


def wrist_weight(sigma_hat, epsilon, w_min):
    """``w`` of eq. 24: 1 for ``sigma_hat >= epsilon``, else ``w_min + (1 - w_min) (sigma_hat / epsilon)^2``."""
    if sigma_hat >= epsilon:
        return 1.0
    return w_min + (1.0 - w_min) * (sigma_hat / epsilon) ** 2


def wrist_normal(J, joint_a, joint_b, n):
    """``n = z_a x z_b`` from the angular rows (3-5) of Jacobian columns ``joint_a``, ``joint_b``, into ``n`` (3,)."""
    ax, ay, az = J[3, joint_a], J[4, joint_a], J[5, joint_a]
    bx, by, bz = J[3, joint_b], J[4, joint_b], J[5, joint_b]
    n[0] = ay * bz - az * by
    n[1] = az * bx - ax * bz
    n[2] = ax * by - ay * bx


def weight_vector(d, w, x):
    """``x <- W x`` for ``W = I - (1 - w) d d^T`` without forming W: d (6,), x (6,), in place."""
    i: cython.Py_ssize_t
    shrink = 1.0 - w
    if shrink == 0.0:
        return
    t = 0.0
    for i in range(6):
        t += d[i] * x[i]
    t *= shrink
    for i in range(6):
        x[i] -= t * d[i]


def weight_columns(d, w, X):
    """``X <- W X`` for ``W = I - (1 - w) d d^T`` without forming W: d (6,), X (6, k), in place."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    shrink = 1.0 - w
    if shrink == 0.0:
        return
    for j in range(X.shape[1]):
        t = 0.0
        for i in range(6):
            t += d[i] * X[i, j]
        t *= shrink
        for i in range(6):
            X[i, j] -= t * d[i]


def weighted_copy(d, w, X, out):
    """``out <- W X`` for ``W = I - (1 - w) d d^T``: d (6,), X and out (6, k)."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    for i in range(6):
        for j in range(X.shape[1]):
            out[i, j] = X[i, j]
    weight_columns(d, w, out)


def output_direction(J, est, vector_code, u):
    """The estimated output singular direction of the estimate's vector ``vector_code`` (``L.V6`` or ``L.V5``), into
    ``u`` (6,): ``J v_hat / ||J v_hat||`` in the joint-space form, ``u_hat`` itself in the task-space form (n > 6),
    where the estimate's vectors are output vectors already.  Returns False, with ``u`` zero, when ``J v_hat``
    vanishes to the last bit: there is no direction.  ``est`` belongs to ``J`` (:mod:`irb_drake.control.layout`)."""
    i: cython.Py_ssize_t
    k: cython.Py_ssize_t
    rows, n = J.shape[0], J.shape[1]
    m = (est.shape[0] - L.ESTIMATE_FIXED_SIZE) // 2  # the estimate holds two vectors of m
    start = L.field_start(vector_code, L.ESTIMATE_FIXED_SIZE, m)  # where the vector starts in the estimate
    if n == m:  # joint space: u = J v / ||J v||
        for i in range(rows):
            s = 0.0
            for k in range(n):
                s += J[i, k] * est[start + k]
            u[i] = s
    else:
        copy_into(u, est[start : start + m])
    norm = 0.0
    for i in range(6):
        norm += u[i] * u[i]
    norm = sqrt(norm)
    if not (norm > 0.0 and isfinite(norm)):
        for i in range(6):
            u[i] = 0.0
        return False
    for i in range(6):
        u[i] /= norm
    return True


def weighting_direction(J, est, settings, d):
    """The direction d (6,) of this cycle's weighting (the module docstring), into ``d``; zero for none.

    ``settings`` is the settings record (:data:`irb_drake.control.layout.CYCLE_SETTINGS`); ``est`` the
    estimate held from the previous cycle (:mod:`irb_drake.control.layout`).  When
    ``J v6_hat`` vanishes to the last bit there is no direction to weight, and d is zero.
    """
    i: cython.Py_ssize_t
    code = settings.weighting
    for i in range(6):
        d[i] = 0.0
    if code == L.WRIST_WEIGHTING:
        wrist_normal(J, settings.wrist_joint_a, settings.wrist_joint_b, d[3:6])
    elif code == L.SINGULAR_DIRECTION_WEIGHTING:
        output_direction(J, est, L.V6, d)


def weighted_jacobians(
    J: np.ndarray, w, wrist_joints: tuple[int, int] = (3, 4), directions: np.ndarray | None = None
) -> np.ndarray:
    """``W J`` over leading (batch) dimensions: ``J`` (..., 6, n), ``w`` (...).

    Along ``directions`` (..., 6), the logged ``weighting_direction`` of a run; without them along the
    wrist normal ``[0; z_a x z_b]`` of each ``J`` itself, of the joints ``wrist_joints`` (eq. 23).
    """
    J = np.asarray(J, dtype=float)
    lead = J.shape[:-2]
    flat = np.ascontiguousarray(J.reshape(-1, *J.shape[-2:]))
    weights = np.ascontiguousarray(np.broadcast_to(np.asarray(w, dtype=float), lead).ravel())
    if directions is None:
        d = np.zeros((flat.shape[0], 6))
        _wrist_directions(flat, wrist_joints[0], wrist_joints[1], d)
    else:
        d = np.ascontiguousarray(np.broadcast_to(np.asarray(directions, dtype=float), (*lead, 6)).reshape(-1, 6))
    out = flat.copy()
    _weighted_batch(d, weights, out)
    return out.reshape(J.shape)


def _wrist_directions(J, joint_a, joint_b, d):
    k: cython.Py_ssize_t
    for k in range(J.shape[0]):
        wrist_normal(J[k], joint_a, joint_b, d[k, 3:6])


def _weighted_batch(d, w, out):
    k: cython.Py_ssize_t
    for k in range(out.shape[0]):
        weight_columns(d[k], w[k], out[k])
