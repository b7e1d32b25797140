"""Singular values of many small matrices at once, compiled: the study's full-SVD reference.

LAPACK through numpy costs about 10 us per 6 x 6 matrix here, almost all of it
call overhead, which would dominate a study of millions of samples.  This is
the one-sided Jacobi (Hestenes) SVD: plane rotations orthogonalise the columns
of ``A`` until every pair is orthogonal to within ``TOLERANCE`` (relative to
their norms); the singular values are then the column norms.  Its singular
values have small relative errors even for tiny values (Demmel and Veselic,
1992), and ``tests/test_study.py`` checks them against LAPACK.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

#: Largest |cos| of the angle between two columns at convergence; the singular values' relative error is
#: of the order of its square.
TOLERANCE = 1e-10
MAX_SWEEPS = 60


@njit(cache=True)
def _jacobi_singular_values(A, work, s):
    rows, n = A.shape
    work[:, :] = A
    for _ in range(MAX_SWEEPS):
        rotated = False
        for i in range(n - 1):
            for j in range(i + 1, n):
                a = 0.0
                b = 0.0
                c = 0.0
                for k in range(rows):
                    a += work[k, i] * work[k, i]
                    b += work[k, j] * work[k, j]
                    c += work[k, i] * work[k, j]
                if abs(c) <= TOLERANCE * math.sqrt(a * b):
                    continue
                rotated = True
                zeta = (b - a) / (2.0 * c)
                t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                cs = 1.0 / math.sqrt(1.0 + t * t)
                sn = cs * t
                for k in range(rows):
                    x = work[k, i]
                    y = work[k, j]
                    work[k, i] = cs * x - sn * y
                    work[k, j] = sn * x + cs * y
        if not rotated:
            break
    for i in range(n):
        total = 0.0
        for k in range(rows):
            total += work[k, i] * work[k, i]
        value = math.sqrt(total)
        j = i  # insertion into the descending order
        while j > 0 and s[j - 1] < value:
            s[j] = s[j - 1]
            j -= 1
        s[j] = value


@njit(parallel=True, cache=True)
def _batch(A, s):
    for m in prange(A.shape[0]):
        work = np.empty((A.shape[1], A.shape[2]))
        _jacobi_singular_values(A[m], work, s[m])


def singular_values(A: np.ndarray) -> np.ndarray:
    """Singular values of each matrix of ``A`` (..., rows, n), rows >= n, descending: (..., n)."""
    A = np.asarray(A, dtype=float)
    if A.ndim < 2 or A.shape[-2] < A.shape[-1]:
        raise ValueError(f"need matrices with at least as many rows as columns, got shape {A.shape}")
    flat = np.ascontiguousarray(A.reshape(-1, *A.shape[-2:]))
    s = np.empty((flat.shape[0], A.shape[-1]))
    _batch(flat, s)
    return s.reshape(*A.shape[:-2], A.shape[-1])
