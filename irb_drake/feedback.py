"""Feedback correction with gain shaping (paper eqs. 25-27).

The task velocity ``v_d`` is replaced by ``v_d + rho K e`` where ``e`` stacks
the translation and orientation errors and ``rho`` switches the correction
off inside the singular region (``shared/paper-notes.md`` section 6).
"""

from __future__ import annotations

import numpy as np


def orientation_error(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    r"""``e_o = 1/2 (n \times n_d + s \times s_d + a \times a_d)`` (paper eq. 26).

    ``R = [n s a]`` is the actual and ``R_d`` the desired orientation, shape
    (..., 3, 3); the result (..., 3) is in the base frame and equals
    ``sin(theta) k`` for an error rotation of angle theta about unit axis k.
    """
    R = np.asarray(R, dtype=float)
    R_d = np.asarray(R_d, dtype=float)
    return 0.5 * np.cross(R, R_d, axisa=-2, axisb=-2).sum(axis=-2)


def pose_error(p_m: np.ndarray, R: np.ndarray, p_d_m: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """``e = [p_d - p; e_o]`` (paper eq. 26), shape (..., 6); metres over radians."""
    e_t = np.asarray(p_d_m, dtype=float) - np.asarray(p_m, dtype=float)
    return np.concatenate([e_t, orientation_error(R, R_d)], axis=-1)


def feedback_shaping(sigma_hat: np.ndarray, epsilon: np.ndarray) -> np.ndarray:
    r"""Gain shaping factor rho of paper eq. 27.

    .. math::
        \rho = \begin{cases} 0 & \hat\sigma_6 \le \varepsilon \\
        \left(\frac{\hat\sigma_6 - \varepsilon}{3\varepsilon}\right)^2 & \varepsilon < \hat\sigma_6 < 4\varepsilon \\
        1 & \hat\sigma_6 \ge 4\varepsilon \end{cases}
    """
    sigma_hat = np.asarray(sigma_hat, dtype=float)
    ramp = ((sigma_hat - epsilon) / (3.0 * epsilon)) ** 2
    return np.where(sigma_hat <= epsilon, 0.0, np.where(sigma_hat >= 4.0 * epsilon, 1.0, ramp))
