"""Feedback correction with gain shaping (paper eqs. 25-27).

The task velocity ``v_d`` is replaced by ``v_d + rho K e`` where ``e`` stacks
the translation and orientation errors and ``rho`` switches the correction
off inside the singular region (``docs/method.md`` section 6).
"""

from __future__ import annotations

import numpy as np


def orientation_error(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    r"""``e_o = 1/2 (n \times n_d + s \times s_d + a \times a_d)`` (paper eq. 26).

    ``R = [n s a]`` is the actual and ``R_d`` the desired orientation, shape
    (..., 3, 3); the result (..., 3) is in the base frame and equals
    ``sin(theta) k`` for an error rotation of angle theta about unit axis k.

    Computed from the identity ``sum_i r_i x d_i = vee(R_d R^T - R R_d^T)``
    (``a x b = vee(b a^T - a b^T)``): with ``E = R_d R^T``,
    ``e_o = 1/2 (E_21 - E_12, E_02 - E_20, E_10 - E_01)``.
    """
    E = np.asarray(R_d, dtype=float) @ np.swapaxes(np.asarray(R, dtype=float), -1, -2)
    return 0.5 * np.stack(
        [E[..., 2, 1] - E[..., 1, 2], E[..., 0, 2] - E[..., 2, 0], E[..., 1, 0] - E[..., 0, 1]], axis=-1
    )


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
