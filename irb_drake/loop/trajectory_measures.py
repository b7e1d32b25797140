"""The end-effector positions and the Jacobian's singular values along many logged runs, compiled.

What the study measures of every sample of every run (:mod:`irb_drake.montecarlo.metrics`): where the end
effector is, and the singular values of ``J`` (and of the weighted ``W J`` of eq. 23, for the weighted schemes),
by the arm's own kinematics (:func:`irb_drake.loop.closed_loop.arm_kinematics`).  Along a run the Jacobian
changes little from one sample to the next, so each sample's SVD starts from the previous sample's right singular
vectors (:func:`irb_drake.control.svd.jacobi_svd_from`) and converges to the same tolerance in a sweep or two.
Runs are computed in parallel blocks without the GIL.
"""

from __future__ import annotations

import cython
import numpy as np
from cython.cimports.irb_drake.control import layout as L
from cython.cimports.irb_drake.control.svd import jacobi_svd, jacobi_svd_from
from cython.cimports.irb_drake.control.weighting import weighted_copy, wrist_normal
from cython.cimports.irb_drake.loop.closed_loop import arm_kinematics

from irb_drake.compiled import run_in_blocks
from irb_drake.control import layout
from irb_drake.model.arm import compiled_arm


def singular_values_along(M, tall, A, columns, V, s, started):
    """The singular values of ``M`` (6, n) into ``s``, from the right vectors ``V`` when ``started``; ``A`` is ``M``
    itself or its transpose (``tall``), whichever has at least as many rows as columns."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    if tall:
        for i in range(M.shape[1]):
            for j in range(6):
                A[i, j] = M[j, i]
    else:
        for i in range(6):
            for j in range(M.shape[1]):
                A[i, j] = M[i, j]
    if started:
        jacobi_svd_from(A, V, columns, V, s)
    else:
        jacobi_svd(A, columns, V, s, True)


def _measure_runs(q, arm, w, weighted, wrist_a, wrist_b, positions, ends, sigma, tracked, work, A, columns, V, V_w, d):
    """Every run of a block, without the GIL (:func:`trajectory_measures`)."""
    r: cython.Py_ssize_t
    k: cython.Py_ssize_t
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    n = q.shape[2]
    last = q.shape[1] - 1
    tall: cython.bint = n > 6
    p: cython.double[:] = work[L.WORK_VECTORS, L.ROW_POSITION, :3]
    R: cython.double[:, :] = work[L.WORK_ORIENTATION, :3, :3]
    J: cython.double[:, :] = work[L.WORK_JACOBIAN, :6, :n]
    WJ: cython.double[:, :] = work[L.WORK_WEIGHTED_JACOBIAN, :6, :n]
    with cython.nogil:
        for r in range(q.shape[0]):
            for k in range(q.shape[1]):
                arm_kinematics(q[r, k], arm, p, R, J, work)
                for i in range(3):
                    positions[r, k, i] = p[i]
                if k == 0 or k == last:
                    for i in range(3):
                        for j in range(3):
                            ends[r, 0 if k == 0 else 1, i, j] = R[i, j]
                singular_values_along(J, tall, A, columns, V, sigma[r, k], k > 0)
                if weighted:
                    for i in range(6):
                        d[i] = 0.0
                    wrist_normal(J, wrist_a, wrist_b, d[3:6])
                    weighted_copy(d, w[r, k], J, WJ)
                    singular_values_along(WJ, tall, A, columns, V_w, tracked[r, k], k > 0)


def trajectory_measures(model, q, wrist_weight=None, wrist_joints: tuple[int, int] = (3, 4)):
    """Positions (runs, samples, 3) [m], the orientations at the first and the last sample (runs, 2, 3, 3) and
    singular values of ``J`` (runs, samples, m) at the logged joint angles ``q`` (runs, samples, n) of ``model``
    (a compiled arm), and with ``wrist_weight`` (runs, samples) those of ``W J`` along the wrist normal of
    ``wrist_joints`` (else None)."""
    arm = compiled_arm(model)
    q = np.ascontiguousarray(q, dtype=float)
    runs, samples, n = q.shape
    m = min(6, n)
    positions = np.empty((runs, samples, 3))
    ends = np.empty((runs, 2, 3, 3))
    sigma = np.empty((runs, samples, m))
    weighted = wrist_weight is not None
    w = np.ascontiguousarray(wrist_weight, dtype=float) if weighted else np.empty((runs, samples))
    tracked = np.empty((runs, samples, m)) if weighted else np.empty((runs, samples, 0))
    side = max(6, n)

    def block(start: int, stop: int) -> None:
        _measure_runs(
            q[start:stop],
            arm,
            w[start:stop],
            weighted,
            wrist_joints[0],
            wrist_joints[1],
            positions[start:stop],
            ends[start:stop],
            sigma[start:stop],
            tracked[start:stop],
            np.empty(layout.work_shape(n)),
            np.empty((side, m)),
            np.empty((side, m)),
            np.empty((m, m)),
            np.empty((m, m)),
            np.empty(6),
        )

    run_in_blocks(runs, block)
    return positions, ends, sigma, (tracked if weighted else None)
