"""The damped normal equations and their solution without an inverse (paper eqs. 4, 28-30).

``(J^T J + lambda^2 I) qdot = J^T v`` (eq. 4) is solved as the paper does: form
``y = J^T v`` (eq. 28), then solve the linear system ``(J^T J + lambda^2 I) qdot = y``
(eq. 29) through the Cholesky factorisation ``J^T J + lambda^2 I = G^T G``
(eq. 30): two triangular solves, ``G^T z = y`` and ``G qdot = z``.  The factor is
reused by the singular-value estimates.

A redundant arm (n > 6) has ``n - 6`` zero singular values in ``J^T J``, which
the estimates would find instead of sigma6; its cycle uses the task-space form
of the same solution (``docs/method.md`` section 8), ``(J J^T + lambda^2 I) y = v``, ``qdot = J^T y``, whose
6 x 6 matrix has the eigenvalues ``sigma_i^2 + lambda^2`` of the six singular
values (:func:`damped_system`, :func:`damped_solution`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_FLOAT = np.dtype(np.float64)


def kernel_array(x) -> np.ndarray:
    """``x`` as the compiled law takes its arrays: a writable, C-contiguous float64 array, ``x`` itself when it is.

    Anything else (a read-only array, as Drake's state values are; a strided view; a list) is copied: Numba
    types such arrays apart and would compile the whole law again for them.  The law only reads its inputs.
    """
    if type(x) is np.ndarray and x.flags.carray and x.dtype is _FLOAT:
        return x
    return np.array(x, dtype=float, order="C")


@njit(cache=True)
def copy_into(dst, src):
    """``dst[:] = src`` for two vectors of one length, as a loop.

    Numba compiles an array-to-array slice assignment with a formatted shape-mismatch error, seconds of
    compilation per caller; the law's code copies with this instead.
    """
    for i in range(src.shape[0]):
        dst[i] = src[i]


@njit(cache=True)
def normal_equations(J, v, lambda2, M, y):
    """``y = J^T v`` (eq. 28) and ``M = J^T J + lambda^2 I``, the matrix of eq. 29, written into ``y`` (n,) and
    ``M`` (n, n)."""
    rows, n = J.shape
    for i in range(n):
        s = 0.0
        for k in range(rows):
            s += J[k, i] * v[k]
        y[i] = s
    damped_gram(J, lambda2, M)


@njit(cache=True)
def damped_gram(A, lambda2, M):
    """``M = A^T A + lambda^2 I`` for A (r, c), into ``M`` (c, c): the joint-space matrix with ``A = J``, the
    task-space one with ``A = J^T``."""
    rows, n = A.shape
    for i in range(n):
        for j in range(i, n):
            s = 0.0
            for k in range(rows):
                s += A[k, i] * A[k, j]
            M[i, j] = s
            M[j, i] = s
        M[i, i] += lambda2


@njit(cache=True)
def cholesky_upper(M, G):
    """Upper triangular ``G`` with ``M = G^T G`` (eq. 30; Golub and Van Loan, algorithm 4.2.2).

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
    """``x`` with ``G^T G x = b`` (eq. 29 through the factor of eq. 30): forward substitution with ``G^T``, back
    substitution with ``G``."""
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


@njit(cache=True)
def damped_system(J, v, lambda2, M, y):
    """The damped system of J (6, n): the joint-space form (eqs. 28-29) when ``M`` is (n, n), the task-space form
    (``M = J J^T + lambda^2 I``, ``y = v``) when ``M`` is (6, 6) and n > 6."""
    if M.shape[0] == J.shape[1]:
        normal_equations(J, v, lambda2, M, y)
    else:
        damped_gram(J.T, lambda2, M)
        copy_into(y, v)


@njit(cache=True)
def damped_solution(G, y, J, qdot):
    """``qdot`` (n,) from the factor ``G`` of :func:`damped_system`'s matrix and its right-hand side ``y``."""
    n = J.shape[1]
    if G.shape[0] == n:
        cholesky_solve(G, y, qdot)
        return
    x = np.empty(G.shape[0])
    cholesky_solve(G, y, x)
    for i in range(n):
        s = 0.0
        for k in range(G.shape[0]):
            s += J[k, i] * x[k]
        qdot[i] = s
