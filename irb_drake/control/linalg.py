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

import cython
from cython.cimports.irb_drake.libm import sqrt


def copy_into(dst, src):
    """``dst[:] = src`` for two vectors of one length."""
    i: cython.Py_ssize_t
    for i in range(src.shape[0]):
        dst[i] = src[i]


def normal_equations(J, v, lambda2, M, y):
    """``y = J^T v`` (eq. 28) and ``M = J^T J + lambda^2 I``, the matrix of eq. 29, written into ``y`` (n,) and
    ``M`` (n, n)."""
    i: cython.Py_ssize_t
    k: cython.Py_ssize_t
    rows, n = J.shape[0], J.shape[1]
    for i in range(n):
        s = 0.0
        for k in range(rows):
            s += J[k, i] * v[k]
        y[i] = s
    damped_gram(J, lambda2, False, M)


def damped_gram(A, lambda2, rows_of_A, M):
    """``M = A^T A + lambda^2 I`` for A (r, c), into ``M`` (c, c): the joint-space matrix with ``A = J``; with
    ``rows_of_A``, ``M = A A^T + lambda^2 I`` (r, r), the task-space one."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    k: cython.Py_ssize_t
    n = M.shape[0]
    inner = A.shape[1] if rows_of_A else A.shape[0]
    for i in range(n):
        for j in range(i, n):
            s = 0.0
            if rows_of_A:
                for k in range(inner):
                    s += A[i, k] * A[j, k]
            else:
                for k in range(inner):
                    s += A[k, i] * A[k, j]
            M[i, j] = s
            M[j, i] = s
        M[i, i] += lambda2


def cholesky_upper(M, G):
    """Upper triangular ``G`` with ``M = G^T G`` (eq. 30; Golub and Van Loan, algorithm 4.2.2).

    Returns False, and leaves ``G`` incomplete, when ``M`` is not numerically positive definite.
    """
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    k: cython.Py_ssize_t
    n = M.shape[0]
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= G[k, j] * G[k, j]
        if not s > 0.0:
            return False
        G[j, j] = sqrt(s)
        for i in range(j + 1, n):
            t = M[j, i]
            for k in range(j):
                t -= G[k, j] * G[k, i]
            G[j, i] = t / G[j, j]
        for i in range(j):
            G[j, i] = 0.0
    return True


def cholesky_solve(G, b, x):
    """``x`` with ``G^T G x = b`` (eq. 29 through the factor of eq. 30): forward substitution with ``G^T``, back
    substitution with ``G``."""
    i: cython.Py_ssize_t
    k: cython.Py_ssize_t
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


def damped_system(J, v, lambda2, M, y):
    """The damped system of J (6, n): the joint-space form (eqs. 28-29) when ``M`` is (n, n), the task-space form
    (``M = J J^T + lambda^2 I``, ``y = v``) when ``M`` is (6, 6) and n > 6."""
    if M.shape[0] == J.shape[1]:
        normal_equations(J, v, lambda2, M, y)
    else:
        damped_gram(J, lambda2, True, M)
        copy_into(y, v)


def damped_solution(G, y, J, qdot, x):
    """``qdot`` (n,) from the factor ``G`` of :func:`damped_system`'s matrix and its right-hand side ``y``;
    ``x`` (6,) is work space for the task-space form."""
    i: cython.Py_ssize_t
    k: cython.Py_ssize_t
    n = J.shape[1]
    if G.shape[0] == n:
        cholesky_solve(G, y, qdot)
        return
    cholesky_solve(G, y, x)
    for i in range(n):
        s = 0.0
        for k in range(G.shape[0]):
            s += J[k, i] * x[k]
        qdot[i] = s
