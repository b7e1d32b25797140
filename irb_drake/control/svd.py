"""The singular value decomposition of small matrices: one-sided Jacobi (Hestenes), compiled, without the GIL.

Plane rotations orthogonalise the columns of ``A`` (rows >= columns) until every pair is orthogonal
to within ``TOLERANCE`` relative to their norms; the singular values are then the column norms, the
accumulated rotations the right singular vectors ``V``, and the columns divided by their norms the
left ones ``U`` (``A V = U Sigma``).  Its singular values have small relative errors even for tiny
values (Demmel and Veselic, 1992); ``tests/control/test_estimator.py`` and ``tests/montecarlo/test_study.py`` check it
against LAPACK.  The law's start and its exact-SVD baseline take the estimates from it
(:mod:`irb_drake.control.estimator`), and the singular-value monitor its values
(:mod:`irb_drake.analysis.singular_values`).
"""

from __future__ import annotations

import cython
from cython.cimports.irb_drake.libm import copysign, sqrt

#: Largest |cos| of the angle between two columns at convergence; the singular values' relative error is
#: of the order of its square.
TOLERANCE = 1e-10
MAX_SWEEPS = 60
_COLUMN_COS_TOLERANCE = cython.declare(cython.double, TOLERANCE)  # the same values, as C constants of the compiled SVD
_MAX_SWEEPS = cython.declare(cython.int, MAX_SWEEPS)


def jacobi_svd(A, columns, V, s, with_vectors):
    """The singular values of ``A`` (rows, n), rows >= n, descending, into ``s`` (n,).

    ``columns`` (rows, n) ends holding ``A V``, whose column j is ``s[j] u_j``; with ``with_vectors``,
    ``V`` (n, n) the right singular vectors as columns, in the order of ``s`` (otherwise ``V`` is not
    touched and the columns are left in the order the rotations gave them).
    """
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    rows, n = A.shape[0], A.shape[1]
    for i in range(rows):
        for j in range(n):
            columns[i, j] = A[i, j]
    if with_vectors:
        for i in range(n):
            for j in range(n):
                V[i, j] = 1.0 if i == j else 0.0
    _orthogonalise(columns, V, s, with_vectors)


def jacobi_svd_from(A, V0, columns, V, s):
    """:func:`jacobi_svd` with vectors, started from the right singular vectors ``V0`` (n, n) of a nearby matrix
    (the previous sample's): the rotations start from ``A V0``, nearly orthogonal already, and converge to the
    same tolerance in fewer sweeps.  ``V`` may be ``V0``."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    k: cython.Py_ssize_t
    rows, n = A.shape[0], A.shape[1]
    for i in range(rows):
        for j in range(n):
            total = 0.0
            for k in range(n):
                total += A[i, k] * V0[k, j]
            columns[i, j] = total
    for i in range(n):
        for j in range(n):
            V[i, j] = V0[i, j]
    _orthogonalise(columns, V, s, True)


def _orthogonalise(columns, V, s, with_vectors):
    """The rotations of :func:`jacobi_svd` on ``columns`` (rows, n), accumulated in ``V`` when ``with_vectors``,
    then the singular values into ``s``, descending, the columns (and vectors) in their order."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    k: cython.Py_ssize_t
    _sweep: cython.int
    rotated: cython.bint
    rows, n = columns.shape[0], columns.shape[1]
    for _sweep in range(_MAX_SWEEPS):
        rotated = False
        for i in range(n - 1):
            for j in range(i + 1, n):
                a = 0.0
                b = 0.0
                c = 0.0
                for k in range(rows):
                    a += columns[k, i] * columns[k, i]
                    b += columns[k, j] * columns[k, j]
                    c += columns[k, i] * columns[k, j]
                if abs(c) <= _COLUMN_COS_TOLERANCE * sqrt(a * b):
                    continue
                rotated = True
                zeta = (b - a) / (2.0 * c)
                t = copysign(1.0, zeta) / (abs(zeta) + sqrt(1.0 + zeta * zeta))
                cs = 1.0 / sqrt(1.0 + t * t)
                sn = cs * t
                for k in range(rows):
                    x = columns[k, i]
                    y = columns[k, j]
                    columns[k, i] = cs * x - sn * y
                    columns[k, j] = sn * x + cs * y
                if with_vectors:
                    for k in range(n):
                        x = V[k, i]
                        y = V[k, j]
                        V[k, i] = cs * x - sn * y
                        V[k, j] = sn * x + cs * y
        if not rotated:
            break
    for i in range(n):
        total = 0.0
        for k in range(rows):
            total += columns[k, i] * columns[k, i]
        s[i] = sqrt(total)
    for i in range(n):  # into descending order, the columns (and vectors) with their values
        best = i
        for j in range(i + 1, n):
            if s[j] > s[best]:
                best = j
        if best != i:
            s[i], s[best] = s[best], s[i]
            if with_vectors:
                for k in range(rows):
                    columns[k, i], columns[k, best] = columns[k, best], columns[k, i]
                for k in range(n):
                    V[k, i], V[k, best] = V[k, best], V[k, i]
