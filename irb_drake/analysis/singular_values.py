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

import cython
import numpy as np
from cython.cimports.irb_drake.control.linalg import copy_into
from cython.cimports.irb_drake.control.weighting import weight_columns
from cython.cimports.libc.math import copysign, sqrt

from irb_drake.compiled import run_in_blocks
from irb_drake.control import layout
from irb_drake.model.kinematics import ClosedFormKinematics, kinematics

#: Largest |cos| of the angle between two columns at convergence; the singular values' relative error is
#: of the order of its square.
TOLERANCE = 1e-10
MAX_SWEEPS = 60
_TOLERANCE = cython.declare(cython.double, TOLERANCE)  # the same values, as C constants of the compiled SVD
_MAX_SWEEPS = cython.declare(cython.int, MAX_SWEEPS)


def _jacobi_singular_values(A, work, s):
    """The singular values of ``A`` (rows, n), rows >= n, descending, into ``s`` (n,); ``work`` (rows, n)."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    k: cython.Py_ssize_t
    _sweep: cython.int
    rotated: cython.bint
    rows, n = A.shape[0], A.shape[1]
    for i in range(rows):
        for j in range(n):
            work[i, j] = A[i, j]
    for _sweep in range(_MAX_SWEEPS):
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
                if abs(c) <= _TOLERANCE * sqrt(a * b):
                    continue
                rotated = True
                zeta = (b - a) / (2.0 * c)
                t = copysign(1.0, zeta) / (abs(zeta) + sqrt(1.0 + zeta * zeta))
                cs = 1.0 / sqrt(1.0 + t * t)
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
        value = sqrt(total)
        j = i  # insertion into the descending order
        while j > 0 and s[j - 1] < value:
            s[j] = s[j - 1]
            j -= 1
        s[j] = value


def _batch(A, s, work):
    m: cython.Py_ssize_t
    with cython.nogil:
        for m in range(A.shape[0]):
            _jacobi_singular_values(A[m], work, s[m])


def singular_values(A: np.ndarray) -> np.ndarray:
    """Singular values of each matrix of ``A`` (..., rows, n), rows >= n, descending: (..., n)."""
    A = np.asarray(A, dtype=float)
    if A.ndim < 2 or A.shape[-2] < A.shape[-1]:
        raise ValueError(f"need matrices with at least as many rows as columns, got shape {A.shape}")
    flat = np.ascontiguousarray(A.reshape(-1, *A.shape[-2:]))
    s = np.empty((flat.shape[0], A.shape[-1]))
    run_in_blocks(len(flat), lambda a, b: _batch(flat[a:b], s[a:b], np.empty(A.shape[-2:])))
    return s.reshape(*A.shape[:-2], A.shape[-1])


def monitor_work_shape(n: int) -> tuple[int, int, int]:
    """Shape of :func:`monitor_values`'s work space for an arm of ``n`` joints."""
    side = max(layout.TASK_SIZE, n)
    return (3, side, side)


def monitor_values(J, w, d, out, work):
    """The singular values of ``W J`` and of ``J`` (6, n), ``W = I - (1 - w) d d^T``, each descending,
    into ``out`` (2 m,), ``m = min(6, n)``: what the singular-value monitor reports.  Where ``W = I``
    (``w = 1`` or ``d = 0``) the two are one computation.  ``work`` is work space
    (:func:`monitor_work_shape`)."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    rows, n = J.shape[0], J.shape[1]
    m = min(rows, n)
    tall = max(rows, n)
    A: cython.double[:, :] = work[0, :tall, :m]
    scratch: cython.double[:, :] = work[1, :tall, :m]
    _tall(J, A)
    _jacobi_singular_values(A, scratch, out[m:])
    identity: cython.bint = w == 1.0
    if not identity:
        identity = True
        for i in range(rows):
            if d[i] != 0.0:
                identity = False
    if identity:
        copy_into(out[:m], out[m:])
        return
    WJ: cython.double[:, :] = work[2, :rows, :n]
    for i in range(rows):
        for j in range(n):
            WJ[i, j] = J[i, j]
    weight_columns(d, w, WJ)
    _tall(WJ, A)
    _jacobi_singular_values(A, scratch, out[:m])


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
    d = np.asarray(d, dtype=float)
    work = np.empty(monitor_work_shape(q.shape[-1]))
    for k in range(q.shape[0]):
        monitor_values(J[k], float(w[k]), d[k], out[k], work)
    return out


def _tall(M, A):
    """``A = M`` (r, c) where r >= c, else ``A = M^T``: the rows >= columns shape the Jacobi SVD takes."""
    i: cython.Py_ssize_t
    k: cython.Py_ssize_t
    rows, n = M.shape[0], M.shape[1]
    for i in range(rows):
        for k in range(n):
            if n <= rows:
                A[i, k] = M[i, k]
            else:
                A[k, i] = M[i, k]


def _monitor_batch(J, w, d, out, work):
    k: cython.Py_ssize_t
    with cython.nogil:
        for k in range(J.shape[0]):
            monitor_values(J[k], w[k], d[k], out[k], work)


def monitor_values_batch(J: np.ndarray, w: np.ndarray, d: np.ndarray) -> np.ndarray:
    """:func:`monitor_values` over leading (batch) dimensions: ``J`` (..., 6, n), ``w`` (...), ``d`` (..., 6)."""
    lead = J.shape[:-2]
    m = min(J.shape[-2:])
    flat = np.ascontiguousarray(J.reshape(-1, *J.shape[-2:]), dtype=float)
    out = np.empty((flat.shape[0], 2 * m))
    weights = np.ascontiguousarray(np.broadcast_to(w, lead).ravel(), dtype=float)
    directions = np.ascontiguousarray(np.broadcast_to(d, (*lead, 6)).reshape(-1, 6), dtype=float)
    shape = monitor_work_shape(J.shape[-1])
    run_in_blocks(
        len(flat), lambda a, b: _monitor_batch(flat[a:b], weights[a:b], directions[a:b], out[a:b], np.empty(shape))
    )
    return out.reshape(*lead, 2 * m)
