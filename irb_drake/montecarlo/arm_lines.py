"""The numerical parts of drawing a run for any arm, compiled: the search for a singular configuration and the
damped Newton steps that follow a line from it (:mod:`irb_drake.montecarlo.arm_trajectories` describes both and
draws the random numbers they take).

Both evaluate the arm's own kinematics (:func:`irb_drake.loop.closed_loop.arm_kinematics`, the batch engine's),
the smallest singular value by the one-sided Jacobi SVD (:mod:`irb_drake.control.svd`), and the
damped Newton step ``dq = J^T (J J^T + damping I)^-1 e`` by the law's own damped least-squares solve
(:func:`irb_drake.control.linalg.damped_system`), without Python.
"""

from __future__ import annotations

import cython
import numpy as np
from cython.cimports.irb_drake.control import layout as L
from cython.cimports.irb_drake.control.feedback import orientation_error
from cython.cimports.irb_drake.control.linalg import cholesky_upper, damped_solution, damped_system
from cython.cimports.irb_drake.loop.closed_loop import arm_kinematics
from cython.cimports.irb_drake.loop.trajectory_measures import singular_values_along
from cython.cimports.libc.math import sqrt

from irb_drake.control import layout


def _check_arm(arm) -> None:
    """A ValueError where ``arm`` is not a compiled arm (``compiled_arm`` gives None for a model that is neither the
    closed form nor a serial chain), before the compiled loops would read it."""
    if arm is None:
        raise ValueError("a compiled arm is needed (irb_drake.model.arm.compiled_arm): None given")


def _smallest_singular_value(q, arm, work, A, columns, V, s):
    """sigma_m of J (6, n) at ``q`` (n,), m = min(6, n)
    (:func:`~irb_drake.loop.trajectory_measures.singular_values_along`)."""
    n = q.shape[0]
    p: cython.double[:] = work[L.WORK_VECTORS, L.ROW_POSITION, :3]
    R: cython.double[:, :] = work[L.WORK_ORIENTATION, :3, :3]
    J: cython.double[:, :] = work[L.WORK_JACOBIAN, :6, :n]
    arm_kinematics(q, arm, p, R, J, work)
    singular_values_along(J, n > 6, A, columns, V, s, False)
    return s[s.shape[0] - 1]


def _search(q, orders, lower, upper, arm, span_rad, points, threshold, trial, work, A, columns, V, s):
    """:func:`singular_search`, in the work arrays ``trial`` ... ``s``."""
    sweep: cython.Py_ssize_t
    o: cython.Py_ssize_t
    t: cython.Py_ssize_t
    i: cython.Py_ssize_t
    n = q.shape[0]
    sigma = _smallest_singular_value(q, arm, work, A, columns, V, s)
    for sweep in range(orders.shape[0]):
        span = span_rad * 0.5**sweep
        for o in range(n):
            j = orders[sweep, o]
            here = q[j]
            for t in range(points):
                value = here - span + 2.0 * span * t / (points - 1)
                value = min(max(value, lower[j]), upper[j])
                for i in range(n):
                    trial[i] = q[i]
                trial[j] = value
                found = _smallest_singular_value(trial, arm, work, A, columns, V, s)
                if found < sigma:
                    q[j], sigma = value, found
            if sigma < threshold:
                return sigma
    return sigma


def singular_search(q, orders, lower, upper, arm, span_rad: float, points: int, threshold: float) -> float:
    """The coordinate search of :mod:`.arm_trajectories` from ``q`` (n,), which it moves: sweep k takes the joints in
    the order ``orders[k]``, each to the best of ``points`` values evenly spaced within +-``span_rad * 2**-k`` of
    where it is (clipped to ``[lower, upper]``), the others held, by sigma_m of J; it stops where sigma_m is below
    ``threshold``.  Returns sigma_m at the final ``q``."""
    _check_arm(arm)
    n = q.shape[0]
    side = max(6, n)
    m = min(6, n)
    return _search(
        q, orders, lower, upper, arm, span_rad, points, threshold, np.empty(n), np.empty(layout.work_shape(n)),
        np.empty((side, m)), np.empty((side, m)), np.empty((m, m)), np.empty(m),
    )  # fmt: skip


def _follow(q, R_d, p_from, p_to, arm, substeps, iterations, damping, tolerance, work, target, e, dq):
    """:func:`follow_line`, in the work arrays ``work`` ... ``dq``."""
    k: cython.Py_ssize_t
    _it: cython.Py_ssize_t
    i: cython.Py_ssize_t
    converged: cython.bint
    n = q.shape[0]
    m = min(6, n)  # the damped system's size: joint space up to six joints, task space beyond
    p: cython.double[:] = work[L.WORK_VECTORS, L.ROW_POSITION, :3]
    R: cython.double[:, :] = work[L.WORK_ORIENTATION, :3, :3]
    J: cython.double[:, :] = work[L.WORK_JACOBIAN, :6, :n]
    M: cython.double[:, :] = work[L.WORK_MATRIX, :m, :m]
    G: cython.double[:, :] = work[L.WORK_FACTOR, :m, :m]
    y: cython.double[:] = work[L.WORK_VECTORS, L.ROW_RIGHT_HAND_SIDE, :m]
    x: cython.double[:] = work[L.WORK_VECTORS, L.ROW_TASK_SOLUTION, :m]
    for k in range(1, substeps + 1):
        for i in range(3):
            target[i] = p_from[i] + (p_to[i] - p_from[i]) * k / substeps
        converged = False
        for _it in range(iterations):
            arm_kinematics(q, arm, p, R, J, work)
            for i in range(3):
                e[i] = target[i] - p[i]
            orientation_error(R, R_d, e[3:6])
            norm = 0.0
            for i in range(6):
                norm += e[i] * e[i]
            if sqrt(norm) < tolerance:
                converged = True
                break
            damped_system(J, e, damping, M, y)  # the damped least-squares solve of the law (control.linalg)
            if not cholesky_upper(M, G):
                return False
            damped_solution(G, y, J, dq, x)
            for i in range(n):
                q[i] += dq[i]
        if not converged:
            return False
    return True


def follow_line(
    q, R_d, p_from, p_to, arm, substeps: int, iterations: int, damping: float, tolerance: float
) -> bool:  # fmt: skip
    """Move ``q`` (n,), at ``p_from`` (3,) [m] with orientation ``R_d`` (3, 3), to ``p_to`` with the same orientation,
    along the line in ``substeps`` steps, each of at most ``iterations`` damped Newton iterations ``q += J^T
    (J J^T + damping I)^-1 e`` until the pose error ``e`` = (position; eq. 26 orientation) is below ``tolerance``
    [m; rad].  False, with ``q`` where it stopped, where a step does not converge."""
    _check_arm(arm)
    n = q.shape[0]
    return _follow(
        q, R_d, p_from, p_to, arm, substeps, iterations, damping, tolerance, np.empty(layout.work_shape(n)),
        np.empty(3), np.empty(6), np.empty(n),
    )  # fmt: skip
