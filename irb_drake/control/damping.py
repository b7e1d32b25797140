"""The variable damping factor (paper eq. 10, ``docs/method.md`` section 3)."""

from __future__ import annotations


def damping_squared(sigma_hat, epsilon, lambda_max, constant):
    """``lambda^2`` of eq. 10 at the estimate ``sigma_hat`` of the smallest singular value.

    ``lambda^2 = 0`` for ``sigma_hat >= epsilon`` and ``(1 - (sigma_hat / epsilon)^2) lambda_max^2``
    inside the singular region; with ``constant`` (a baseline) ``lambda_max^2`` everywhere.
    """
    if constant:
        return lambda_max * lambda_max
    if sigma_hat >= epsilon:
        return 0.0
    return (1.0 - (sigma_hat / epsilon) ** 2) * lambda_max * lambda_max
