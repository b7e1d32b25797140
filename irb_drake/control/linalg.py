"""The damped normal equations and their solution without an inverse (paper eqs. 4, 28-30).

``(J^T J + lambda^2 I) qdot = J^T v`` (eq. 4) is solved as the paper does: form
``y = J^T v`` and ``M = J^T J + lambda^2 I`` (eq. 28), factor ``M = G^T G`` by
Cholesky (eq. 29), then two triangular solves ``G^T z = y``, ``G qdot = z``
(eq. 30).  The factor is reused by the singular-value estimates.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def normal_equations(J, v, lambda2, M, y):
    """``M = J^T J + lambda^2 I`` and ``y = J^T v`` (eq. 28), written into ``M`` (n, n) and ``y`` (n,)."""
    rows, n = J.shape
    for i in range(n):
        s = 0.0
        for k in range(rows):
            s += J[k, i] * v[k]
        y[i] = s
        for j in range(i, n):
            s = 0.0
            for k in range(rows):
                s += J[k, i] * J[k, j]
            M[i, j] = s
            M[j, i] = s
        M[i, i] += lambda2


@njit(cache=True)
def cholesky_upper(M, G):
    """Upper triangular ``G`` with ``M = G^T G`` (eq. 29; Golub and Van Loan, algorithm 4.2.2).

    Returns False, and leaves ``G`` incomplete, when ``M`` is not numerically positive definite.
    """
    n = M.shape[0]
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= G[k, j] * G[k, j]
        if not s > 0.0:
            return False
        G[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            t = M[j, i]
            for k in range(j):
                t -= G[k, j] * G[k, i]
            G[j, i] = t / G[j, j]
        for i in range(j):
            G[j, i] = 0.0
    return True


@njit(cache=True)
def cholesky_solve(G, b, x):
    """``x`` with ``G^T G x = b`` (eq. 30): forward substitution with ``G^T``, back substitution with ``G``."""
    n = G.shape[0]
    for i in range(n):
        t = b[i]
        for k in range(i):
            t -= G[k, i] * x[k]
        x[i] = t / G[i, i]
    for i in range(n - 1, -1, -1):
        t = x[i]
        for k in range(i + 1, n):
            t -= G[i, k] * x[k]
        x[i] = t / G[i, i]
