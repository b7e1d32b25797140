"""Singular values of small matrices, compiled: the monitor's and the study's full-SVD reference.

LAPACK through numpy costs about 10 us per 6 x 6 matrix here, almost all of it
call overhead, which would dominate a study of millions of samples.  These are
the one-sided Jacobi (Hestenes) SVD of :mod:`irb_drake.control.svd` (the one the
law's start uses), its singular values only; ``tests/montecarlo/test_study.py`` checks them
against LAPACK.
"""

from __future__ import annotations

import cython
import numpy as np
from cython.cimports.irb_drake.control.linalg import copy_into
from cython.cimports.irb_drake.control.svd import jacobi_svd
from cython.cimports.irb_drake.control.weighting import weighted_copy

from irb_drake.compiled import run_in_blocks
from irb_drake.control import layout
from irb_drake.model.kinematics import ClosedFormKinematics, kinematics


def _batch(A, s, work):
    m: cython.Py_ssize_t
    with cython.nogil:
        for m in range(A.shape[0]):
            jacobi_svd(A[m], work, work, s[m], False)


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
    rows, n = J.shape[0], J.shape[1]
    m = min(rows, n)
    tall = max(rows, n)
    A: cython.double[:, :] = work[0, :tall, :m]
    scratch: cython.double[:, :] = work[1, :tall, :m]
    _tall(J, A)
    jacobi_svd(A, scratch, scratch, out[m:], False)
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
    weighted_copy(d, w, J, WJ)
    _tall(WJ, A)
    jacobi_svd(A, scratch, scratch, out[:m], False)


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
