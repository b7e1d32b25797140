"""Damped least-squares solution with variable damping (paper eqs. 4, 8, 10, 28-30).

References
----------
S. Chiaverini, B. Siciliano, O. Egeland, "Review of the damped least-squares
inverse kinematics with experiments on an industrial robot manipulator",
IEEE Trans. Control Systems Technology 2(2), 1994; restated in
``docs/method.md`` sections 3 and 4.
"""

from __future__ import annotations

import numpy as np

from .linalg import cholesky_solve, cholesky_upper


def damping_squared(sigma_hat: np.ndarray, epsilon: np.ndarray, lambda_max: np.ndarray) -> np.ndarray:
    r"""Variable damping factor squared, paper eq. 10.

    .. math::
        \lambda^2 = \begin{cases} 0 & \hat\sigma_6 \ge \varepsilon \\
        \left(1 - (\hat\sigma_6/\varepsilon)^2\right)\lambda_{max}^2 & \text{otherwise}\end{cases}

    ``sigma_hat`` is the estimate of the smallest singular value, ``epsilon``
    the size of the singular region and ``lambda_max`` the largest damping (all
    in the Jacobian's units; broadcast together). Continuous at the border.
    """
    sigma_hat = np.asarray(sigma_hat, dtype=float)
    ratio2 = (sigma_hat / epsilon) ** 2
    return np.where(sigma_hat >= epsilon, 0.0, (1.0 - ratio2) * np.square(lambda_max))


def damped_normal_matrix(J: np.ndarray, lambda2: np.ndarray) -> np.ndarray:
    """``M = J^T J + lambda^2 I`` (left side of paper eq. 4), shape (..., 6, 6)."""
    J = np.asarray(J, dtype=float)
    n = J.shape[-1]
    JtJ = np.swapaxes(J, -1, -2) @ J
    return JtJ + np.asarray(lambda2, dtype=float)[..., None, None] * np.eye(n)


def dls_solve(J: np.ndarray, v: np.ndarray, lambda2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Solve ``(J^T J + \lambda^2 I) \dot q = J^T v`` by Cholesky (paper eqs. 4, 28-30).

    Returns ``(qdot, G, ok)``: the joint velocity (..., 6), the upper Cholesky
    factor ``G`` with ``J^T J + lambda^2 I = G^T G`` (reused by the
    singular-value estimator), and ``ok``, False where the matrix was not
    numerically positive definite (then ``qdot`` is zero there).
    """
    M = damped_normal_matrix(J, lambda2)
    G, ok = cholesky_upper(M)
    y = (np.swapaxes(J, -1, -2) @ np.asarray(v, dtype=float)[..., None])[..., 0]  # y = J^T v, eq. 28
    qdot = cholesky_solve(G, y)
    if not ok.all():
        qdot = np.where(ok[..., None], qdot, 0.0)
    return qdot, G, ok
