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
from cython.cimports.irb_drake.control.svd import jacobi_svd
from cython.cimports.irb_drake.libm import sqrt
from cython.cimports.irb_drake.loop.closed_loop import arm_kinematics
from cython.cimports.irb_drake.loop.trajectory_measures import singular_values_along

from irb_drake.control import layout


def _check_arm(arm) -> None:
    """A ValueError where ``arm`` is not a compiled arm (``compiled_arm`` gives None for a model that is neither the
    closed form nor a serial chain), before the compiled loops would read it."""
    if arm is None:
        raise ValueError("a compiled arm is needed (irb_drake.model.arm.compiled_arm): None given")


#: What :func:`singular_search` minimises besides sigma_m, by name: nothing, or a measure of :func:`kind_measures`.
SEARCH_KINDS = {"any": 0, "wrist": 1, "elbow": 2, "shoulder": 3}
_ANY = cython.declare(cython.int, SEARCH_KINDS["any"])
_WRIST = cython.declare(cython.int, SEARCH_KINDS["wrist"])
_ELBOW = cython.declare(cython.int, SEARCH_KINDS["elbow"])
_SHOULDER = cython.declare(cython.int, SEARCH_KINDS["shoulder"])
#: The measure the search keeps the other kinds at, at least (it adds the shortfall).
SEARCH_SEPARATION = 0.04
_SEPARATION = cython.declare(cython.double, SEARCH_SEPARATION)


def _smallest_of(S, C, V, s):
    """The smallest singular value of ``S`` (rows >= columns), in the work arrays ``C``, ``V``, ``s`` of its shape."""
    i: cython.Py_ssize_t
    jacobi_svd(S, C, V, s, False)
    smallest = s[0]
    for i in range(1, s.shape[0]):
        smallest = min(smallest, s[i])
    return smallest


def _foot(p, J, a, b, x):
    """Into ``x`` (3,): the point of joint ``a``'s axis nearest joint ``b``'s (the foot of ``p`` on axis ``a`` where the
    two are parallel); each axis passes through the foot of ``p`` on it, ``p + z x v``, from its column of J."""
    ax0 = p[0] + J[4, a] * J[2, a] - J[5, a] * J[1, a]
    ax1 = p[1] + J[5, a] * J[0, a] - J[3, a] * J[2, a]
    ax2 = p[2] + J[3, a] * J[1, a] - J[4, a] * J[0, a]
    d0 = p[0] + J[4, b] * J[2, b] - J[5, b] * J[1, b] - ax0
    d1 = p[1] + J[5, b] * J[0, b] - J[3, b] * J[2, b] - ax1
    d2 = p[2] + J[3, b] * J[1, b] - J[4, b] * J[0, b] - ax2
    c = J[3, a] * J[3, b] + J[4, a] * J[4, b] + J[5, a] * J[5, b]
    den = 1.0 - c * c
    t = 0.0
    if den > 1e-9:
        t = ((d0 * J[3, a] + d1 * J[4, a] + d2 * J[5, a]) - c * (d0 * J[3, b] + d1 * J[4, b] + d2 * J[5, b])) / den
    x[0], x[1], x[2] = ax0 + t * J[3, a], ax1 + t * J[4, a], ax2 + t * J[5, a]


def _point_columns(p, J, x, first, count, S):
    """Into the rows of ``S``: the velocity of the point ``x`` (3,) by joints ``first`` ... ``first + count - 1``,
    ``v_j + z_j x (x - p)``, one joint a row; returns the largest of their norms [m]."""
    j: cython.Py_ssize_t
    r0, r1, r2 = x[0] - p[0], x[1] - p[1], x[2] - p[2]
    scale = 0.0
    for j in range(count):
        k = first + j
        S[j, 0] = J[0, k] + J[4, k] * r2 - J[5, k] * r1
        S[j, 1] = J[1, k] + J[5, k] * r0 - J[3, k] * r2
        S[j, 2] = J[2, k] + J[3, k] * r1 - J[4, k] * r0
        scale = max(scale, sqrt(S[j, 0] * S[j, 0] + S[j, 1] * S[j, 1] + S[j, 2] * S[j, 2]))
    return scale


def _kind_measure(kind, p, J, S, C, V, s, x):
    """The measure ``kind`` (a value of :data:`SEARCH_KINDS` but ``"any"``) of the arm at the pose ``p`` (3,) with
    Jacobian ``J`` (6, n) (:func:`kind_measures`), in the work arrays ``S`` (max(3, n - 2), 3), ``C`` alike, ``V``
    (3, 3), ``s`` (3,) and ``x`` (3,)."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    n = J.shape[1]
    if kind == _WRIST:
        for i in range(3):
            for j in range(3):
                S[i, j] = J[3 + i, n - 3 + j]
        return _smallest_of(S[:3, :3], C[:3, :3], V, s)
    if kind == _ELBOW:
        _foot(p, J, n - 3, n - 2, x)
        scale = _point_columns(p, J, x, n - 5, 2, S)
        if scale <= 0.0:
            return 0.0
        for i in range(3):  # the two rows as columns (3, 2), in C; S is the SVD's work now
            C[i, 0], C[i, 1] = S[0, i], S[1, i]
        return _smallest_of(C[:3, :2], S[:3, :2], V[:2, :2], s[:2]) / scale
    _foot(p, J, n - 2, n - 1, x)
    scale = _point_columns(p, J, x, 0, n - 2, S)
    if scale <= 0.0:
        return 0.0
    return _smallest_of(S[: n - 2, :3], C[: n - 2, :3], V, s) / scale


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


def _objective(q, arm, kind, work, A, columns, V, s, S, C, V3, s3, x):
    """sigma_m of J at ``q``; for a kind, plus its measure and, for each other kind whose measure is below
    :data:`SEARCH_SEPARATION`, the shortfall."""
    k: cython.int
    n = q.shape[0]
    total = _smallest_singular_value(q, arm, work, A, columns, V, s)
    if kind == _ANY:
        return total
    p: cython.double[:] = work[L.WORK_VECTORS, L.ROW_POSITION, :3]
    J: cython.double[:, :] = work[L.WORK_JACOBIAN, :6, :n]
    for k in range(_WRIST, _SHOULDER + 1):
        measure = _kind_measure(k, p, J, S, C, V3, s3, x)
        total += measure if k == kind else max(0.0, _SEPARATION - measure)
    return total


def _search(
    q, orders, lower, upper, arm, kind, span_rad, points, threshold, trial, work, A, columns, V, s, S, C, V3, s3, x
):
    """:func:`singular_search`, in the work arrays ``trial`` ... ``x``."""
    sweep: cython.Py_ssize_t
    o: cython.Py_ssize_t
    t: cython.Py_ssize_t
    i: cython.Py_ssize_t
    n = q.shape[0]
    best = _objective(q, arm, kind, work, A, columns, V, s, S, C, V3, s3, x)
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
                found = _objective(trial, arm, kind, work, A, columns, V, s, S, C, V3, s3, x)
                if found < best:
                    q[j], best = value, found
            if best < threshold:
                return best
    return best


def singular_search(
    q, orders, lower, upper, arm, span_rad: float, points: int, threshold: float, kind: str = "any"
) -> float:
    """The coordinate search of :mod:`.arm_trajectories` from ``q`` (n,), which it moves: sweep k takes the joints in
    the order ``orders[k]``, each to the best of ``points`` values evenly spaced within +-``span_rad * 2**-k`` of
    where it is (clipped to ``[lower, upper]``), the others held, by sigma_m of J plus, for a ``kind`` of
    :func:`kind_measures` (a key of :data:`SEARCH_KINDS`; none for ``"any"``), its measure and each other kind's
    shortfall from :data:`SEARCH_SEPARATION`; it stops where that sum is below ``threshold``.  Returns the sum at
    the final ``q``."""
    _check_arm(arm)
    code = SEARCH_KINDS[kind]
    n = q.shape[0]
    side = max(6, n)
    m = min(6, n)
    S, C, V3, s3, x = _measure_work(n)
    return _search(
        q,
        orders,
        lower,
        upper,
        arm,
        code,
        span_rad,
        points,
        threshold,
        np.empty(n),
        np.empty(layout.work_shape(n)),
        np.empty((side, m)),
        np.empty((side, m)),
        np.empty((m, m)),
        np.empty(m),
        S,
        C,
        V3,
        s3,
        x,
    )


def _measure_work(n: int) -> tuple:
    """The work arrays of :func:`_kind_measure` for an arm of ``n`` joints."""
    rows = max(3, n - 2)
    return np.empty((rows, 3)), np.empty((rows, 3)), np.empty((3, 3)), np.empty(3), np.empty(3)


def kind_measures(q, arm) -> tuple[float, float, float]:
    """How near the arm is, at ``q`` (n,), to each kind of singularity, as ``(wrist, elbow, shoulder)``, each 0 at its
    kind, from J's columns (``v_j`` the velocity of the end effector, ``z_j`` the axis; a point ``x`` moves at
    ``v_j + z_j x (x - p)``):

    * wrist: the smallest singular value of the last three joints' axes, 0 where they are coplanar (the two parallel
      axes of a spherical wrist, or of the UR's at q5 = 0);
    * elbow: the velocities of the first wrist joint's axis (its point nearest the next axis) by the two joints
      before it (joints 2 and 3 of six), their smaller singular value over the larger norm: 0 where both move it
      along one line, the arm stretched or folded;
    * shoulder: the velocities of the wrist point (the point of the second-last axis nearest the last) by every
      joint before the last two, their third singular value over the largest norm: 0 where they cannot move it
      every way (on a six-joint arm with a wrist, the wrist point on the first axis, or in the plane of the first
      two).
    """
    _check_arm(arm)
    n = q.shape[0]
    work = np.empty(layout.work_shape(n))
    p: cython.double[:] = work[L.WORK_VECTORS, L.ROW_POSITION, :3]
    R: cython.double[:, :] = work[L.WORK_ORIENTATION, :3, :3]
    J: cython.double[:, :] = work[L.WORK_JACOBIAN, :6, :n]
    arm_kinematics(np.ascontiguousarray(q, dtype=float), arm, p, R, J, work)
    S, C, V3, s3, x = _measure_work(n)
    return (
        _kind_measure(_WRIST, p, J, S, C, V3, s3, x),
        _kind_measure(_ELBOW, p, J, S, C, V3, s3, x),
        _kind_measure(_SHOULDER, p, J, S, C, V3, s3, x),
    )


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
            # the damped least-squares solve of the law (control.linalg), damped by |e|^2 once that is smaller
            damped_system(J, e, min(damping, norm), M, y)
            if not cholesky_upper(M, G):
                return False
            damped_solution(G, y, J, dq, x)
            for i in range(n):
                q[i] += dq[i]
        if not converged:
            return False
    return True


def follow_line(q, R_d, p_from, p_to, arm, substeps: int, iterations: int, damping: float, tolerance: float) -> bool:
    """Move ``q`` (n,), at ``p_from`` (3,) [m] with orientation ``R_d`` (3, 3), to ``p_to`` with the same orientation,
    along the line in ``substeps`` steps, each of at most ``iterations`` damped Newton iterations ``q += J^T
    (J J^T + mu I)^-1 e``, ``mu = min(damping, |e|^2)`` (Levenberg-Marquardt's rule of Yamashita and Fukushima,
    which converges where the solution is singular), until the pose error ``e`` = (position; eq. 26 orientation)
    is below ``tolerance`` [m; rad].  False, with ``q`` where it stopped, where a step does not converge."""
    _check_arm(arm)
    n = q.shape[0]
    return _follow(
        q,
        R_d,
        p_from,
        p_to,
        arm,
        substeps,
        iterations,
        damping,
        tolerance,
        np.empty(layout.work_shape(n)),
        np.empty(3),
        np.empty(6),
        np.empty(n),
    )
