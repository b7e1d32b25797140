"""Singular values of small matrices, compiled: the monitor's and the study's full-SVD reference.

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

from irb_drake.control import layout
from irb_drake.control.linalg import copy_into, kernel_array
from irb_drake.control.weighting import weight_along
from irb_drake.model.kinematics import ClosedFormKinematics, kinematics

#: Largest |cos| of the angle between two columns at convergence; the singular values' relative error is
#: of the order of its square.
TOLERANCE = 1e-10
MAX_SWEEPS = 60


@njit(cache=True)
def _jacobi_singular_values(A, work, s):
    rows, n = A.shape
    for i in range(rows):
        for j in range(n):
            work[i, j] = A[i, j]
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


@njit(cache=True)
def monitor_values(J, w, d, out):
    """The singular values of ``W J`` and of ``J`` (6, n), ``W = I - (1 - w) d d^T``, each descending,
    into ``out`` (2 m,), ``m = min(6, n)``: what the singular-value monitor reports.  Where ``W = I``
    (``w = 1`` or ``d = 0``) the two are one computation."""
    rows, n = J.shape
    m = min(rows, n)
    A = np.empty((max(rows, n), m))
    work = np.empty_like(A)
    _tall(J, A)
    _jacobi_singular_values(A, work, out[m:])
    identity = w == 1.0
    if not identity:
        identity = True
        for i in range(rows):
            if d[i] != 0.0:
                identity = False
    if identity:
        copy_into(out[:m], out[m:])
        return
    WJ = J.copy()
    weight_along(d, w, WJ)
    _tall(WJ, A)
    _jacobi_singular_values(A, work, out[:m])


def monitor_values_of_run(model, q_rad: np.ndarray, w: np.ndarray, d: np.ndarray) -> np.ndarray:
    """What a :class:`~irb_drake.systems.SingularValueMonitor` reports at each sample of a run: :func:`monitor_values`
    of the Jacobian of ``model`` (a :class:`~irb_drake.model.kinematics.KinematicModel`) at the logged ``q``
    (samples, n), weighted by the logged ``w`` (samples,) and ``d`` (samples, 6).  (samples, 2 m).

    Each sample is the monitor's own computation on the values it would have read, so the result is the
    monitor's bit for bit.
    """
    q = np.asarray(q_rad, dtype=float)
    if isinstance(model, ClosedFormKinematics):  # one compiled pass of the function pose_and_jacobian calls
        J = kinematics(q, model.robot).J
    else:
        J = np.array([model.pose_and_jacobian(x)[2] for x in q], dtype=float)
    m = layout.solve_size(q.shape[-1])
    out = np.empty((q.shape[0], 2 * m))
    # kernel_array: the monitor's argument types, once for every row (a log's columns are strided or read-only
    # views, which Numba types apart)
    d = kernel_array(d)
    for k in range(q.shape[0]):
        monitor_values(J[k], float(w[k]), d[k], out[k])
    return out


@njit(cache=True)
def _tall(M, A):
    """``A = M`` (r, c) where r >= c, else ``A = M^T``: the rows >= columns shape the Jacobi SVD takes."""
    rows, n = M.shape
    for i in range(rows):
        for k in range(n):
            if n <= rows:
                A[i, k] = M[i, k]
            else:
                A[k, i] = M[i, k]


@njit(parallel=True, cache=True)
def _monitor_batch(J, w, d, out):
    for k in prange(J.shape[0]):
        monitor_values(J[k], w[k], d[k], out[k])


def monitor_values_batch(J: np.ndarray, w: np.ndarray, d: np.ndarray) -> np.ndarray:
    """:func:`monitor_values` over leading (batch) dimensions: ``J`` (..., 6, n), ``w`` (...), ``d`` (..., 6)."""
    lead = J.shape[:-2]
    m = min(J.shape[-2:])
    flat = np.ascontiguousarray(J.reshape(-1, *J.shape[-2:]), dtype=float)
    out = np.empty((flat.shape[0], 2 * m))
    _monitor_batch(
        flat,
        np.ascontiguousarray(np.broadcast_to(w, lead).ravel(), dtype=float),
        np.ascontiguousarray(np.broadcast_to(d, (*lead, 6)).reshape(-1, 6), dtype=float),
        out,
    )
    return out.reshape(*lead, 2 * m)
