"""Weighted DLS for the wrist singularity: user-defined accuracy (paper eqs. 18-24).

At the wrist singularity of a spherical wrist the one angular-velocity
component the wrist cannot produce is along ``n = z4 x z5``, normal to the axes
of joints 4 and 5.  Down-weighting it trades orientation accuracy about ``n``
for translation accuracy (``docs/method.md`` section 5).
"""

from __future__ import annotations

import numpy as np


def wrist_weight(sigma_hat: np.ndarray, epsilon: np.ndarray, w_min: np.ndarray) -> np.ndarray:
    r"""Weighting factor of paper eq. 24.

    .. math::
        w = \begin{cases} 1 & \hat\sigma_6 \ge \varepsilon \\
        w_{min} + (1 - w_{min}) (\hat\sigma_6/\varepsilon)^2 & \text{otherwise}\end{cases}

    With ``w_min = 1`` the weight is 1 everywhere and the weighted scheme is
    the plain DLS.
    """
    sigma_hat = np.asarray(sigma_hat, dtype=float)
    inside = w_min + (1.0 - w_min) * (sigma_hat / epsilon) ** 2
    return np.where(sigma_hat >= epsilon, 1.0, inside)


def wrist_normal(z4: np.ndarray, z5: np.ndarray) -> np.ndarray:
    """Unit normal ``n = z4 x z5`` to the axes of joints 4 and 5 (they are orthogonal)."""
    a, b = np.asarray(z4, dtype=float), np.asarray(z5, dtype=float)
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def weighting_matrix(n: np.ndarray, w: np.ndarray) -> np.ndarray:
    r"""``W = blockdiag(I_3, I_3 - (1 - w) n n^T)`` (paper eq. 23), shape (..., 6, 6).

    Scales the angular-velocity component along unit vector ``n`` by ``w`` and
    leaves the other five task components untouched.
    """
    n = np.asarray(n, dtype=float)
    w = np.asarray(w, dtype=float)
    shape = np.broadcast_shapes(n.shape[:-1], w.shape)
    W = np.broadcast_to(np.eye(6), (*shape, 6, 6)).copy()
    W[..., 3:, 3:] -= (1.0 - w)[..., None, None] * n[..., :, None] * n[..., None, :]
    return W


def apply_weighting(n: np.ndarray, w: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``W X`` for the W of eq. 23 without forming W: X (..., 6) or (..., 6, k).

    Only the angular rows change: ``X[3:] - (1 - w) n (n^T X[3:])``.
    """
    X = np.asarray(X, dtype=float)
    n = np.asarray(n, dtype=float)
    scale = 1.0 - np.asarray(w, dtype=float)
    out = X.copy()
    if X.ndim == n.ndim:  # a task vector per run
        out[..., 3:] -= (scale * np.sum(n * X[..., 3:], axis=-1))[..., None] * n
    else:  # a matrix per run
        out[..., 3:, :] -= scale[..., None, None] * n[..., :, None] * (n[..., None, :] @ X[..., 3:, :])
    return out
