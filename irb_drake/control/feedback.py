"""Feedback correction with gain shaping (paper eqs. 25-27, ``docs/method.md`` section 6).

The paper shapes the whole correction: ``v = v_d + rho K e`` (``ik.shaped_feedback = "all"``).  Beyond the
paper, ``"singular_directions"`` shapes only its components along the estimated near-degenerate output
directions (:func:`singular_direction_feedback`): a reachable target is then reached from inside the
singular region too, and nothing winds up along the direction the arm cannot move in.
"""

from __future__ import annotations

import cython
import numpy as np
from cython.cimports.irb_drake.control import layout as L
from cython.cimports.irb_drake.control.weighting import output_direction
from cython.cimports.irb_drake.libm import sqrt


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


def spatial_within(x, translation_bound, rotation_bound):
    """Whether a spatial vector ``x`` (6,), a velocity or a pose error, has a translation part of norm at most
    ``translation_bound`` [m/s or m] and a rotation part at most ``rotation_bound`` [rad/s or rad]."""
    translation = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
    rotation = sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5])
    return translation <= translation_bound and rotation <= rotation_bound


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


def _shape_along(u, rho, limit, c):
    """``c``'s component ``t = u . c`` along the unit ``u`` becomes ``rho t + (1 - rho) clip(t, -limit, limit)``."""
    i: cython.Py_ssize_t
    t = 0.0
    for i in range(6):
        t += u[i] * c[i]
    shaped = rho * t + (1.0 - rho) * min(max(t, -limit), limit)
    for i in range(6):
        c[i] += (shaped - t) * u[i]


def singular_direction_feedback(Jt, est, epsilon, lambda_max, escape_speed_rad_s, shaping, track_sigma5, c, u6, u5):
    """The weighted correction ``c = W K e`` (6,) shaped in place by rho of eq. 27, only along the near-degenerate
    output directions of the weighted task ``Jt = W J``.

    Along ``u6 = Jt v6_hat / ||Jt v6_hat||`` the component ``t = u6 . c`` becomes
    ``rho6 t + (1 - rho6) clip(t, +-c_max)``, with ``rho6`` of ``sigma6_hat`` and
    ``c_max = 2 lambda_max escape_speed_rad_s``; with ``track_sigma5`` the same along ``u5`` (of ``v5_hat``, made
    orthogonal to u6) with ``rho5`` of ``sigma5_hat``.  Every other component keeps the full gain.  The shaping is
    done where the solve damps, in the weighted task space: there u6 is the direction the damped inverse loses.

    So outside the singular region ``c = W K e``.  Inside it the paper's rho = 0 leaves the error along u6 without
    any correction, and a reachable target is never reached; here a small error along u6 is still corrected
    at the full gain, and a large one at the bounded rate ``c_max``, which the damped inverse (largest gain
    ``1 / (2 lambda)``) turns into joint speeds of at most about ``escape_speed_rad_s`` (the cycle passes the
    slowest joint's speed limit): the correction moves the arm along v6, out of the singular region, as fast as
    the arm can, and nothing winds up.  ``est`` is the estimate of ``Jt`` (6, n);
    ``u6``, ``u5`` (6,) are work space."""
    i: cython.Py_ssize_t
    limit = 2.0 * lambda_max * escape_speed_rad_s
    rho6 = feedback_shaping(est[L.SIGMA6], epsilon, shaping)
    have6: cython.bint = output_direction(Jt, est, L.V6, u6)
    if track_sigma5:
        rho5 = feedback_shaping(est[L.SIGMA5], epsilon, shaping)
        if rho5 < 1.0 and output_direction(Jt, est, L.V5, u5):
            t = 0.0
            for i in range(6):
                t += u5[i] * u6[i]
            norm = 0.0
            for i in range(6):
                u5[i] -= t * u6[i]
                norm += u5[i] * u5[i]
            norm = sqrt(norm)
            if norm > 1e-6:
                for i in range(6):
                    u5[i] /= norm
                _shape_along(u5, rho5, limit, c)
    if have6 and rho6 < 1.0:
        _shape_along(u6, rho6, limit, c)
