"""Feedback correction with gain shaping (paper eqs. 25-27, ``docs/method.md`` section 6)."""

from __future__ import annotations

import cython
import numpy as np


def orientation_error(R, R_d, e_o):
    """``e_o = 1/2 (n x n_d + s x s_d + a x a_d)`` of eq. 26 for ``R = [n s a]``, into ``e_o`` (3,) [rad].

    Computed from the identity ``sum_i r_i x d_i = vee(R_d R^T - R R_d^T)``: with ``E = R_d R^T``,
    ``e_o = 1/2 (E_21 - E_12, E_02 - E_20, E_10 - E_01)``; it is ``sin(theta) k`` for an error rotation
    of angle theta about the unit axis k.
    """
    E10 = R_d[1, 0] * R[0, 0] + R_d[1, 1] * R[0, 1] + R_d[1, 2] * R[0, 2]
    E01 = R_d[0, 0] * R[1, 0] + R_d[0, 1] * R[1, 1] + R_d[0, 2] * R[1, 2]
    E20 = R_d[2, 0] * R[0, 0] + R_d[2, 1] * R[0, 1] + R_d[2, 2] * R[0, 2]
    E02 = R_d[0, 0] * R[2, 0] + R_d[0, 1] * R[2, 1] + R_d[0, 2] * R[2, 2]
    E21 = R_d[2, 0] * R[1, 0] + R_d[2, 1] * R[1, 1] + R_d[2, 2] * R[1, 2]
    E12 = R_d[1, 0] * R[2, 0] + R_d[1, 1] * R[2, 1] + R_d[1, 2] * R[2, 2]
    e_o[0] = 0.5 * (E21 - E12)
    e_o[1] = 0.5 * (E02 - E20)
    e_o[2] = 0.5 * (E10 - E01)


def pose_error(p, R, p_d, R_d, e):
    """``e = [p_d - p; e_o]`` of eq. 26 into ``e`` (6,): metres over radians."""
    i: cython.Py_ssize_t
    for i in range(3):
        e[i] = p_d[i] - p[i]
    orientation_error(R, R_d, e[3:6])


def orientation_errors(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """:func:`orientation_error` over leading (batch) dimensions: ``R``, ``R_d`` (..., 3, 3) -> (..., 3)."""
    R, R_d = np.broadcast_arrays(np.asarray(R, dtype=float), np.asarray(R_d, dtype=float))
    flat_R = np.ascontiguousarray(R.reshape(-1, 3, 3))
    flat_d = np.ascontiguousarray(R_d.reshape(-1, 3, 3))
    out = np.empty((flat_R.shape[0], 3))
    for k in range(flat_R.shape[0]):
        orientation_error(flat_R[k], flat_d[k], out[k])
    return out.reshape(*R.shape[:-2], 3)


def feedback_shaping(sigma_hat, epsilon, shaping):
    """``rho`` of eq. 27: 0 for ``sigma_hat <= epsilon``, ``((sigma_hat - epsilon) / (3 epsilon))^2`` up to
    ``4 epsilon``, then 1; without ``shaping`` (an ablation) 1 everywhere."""
    if not shaping:
        return 1.0
    if sigma_hat <= epsilon:
        return 0.0
    if sigma_hat >= 4.0 * epsilon:
        return 1.0
    return ((sigma_hat - epsilon) / (3.0 * epsilon)) ** 2
