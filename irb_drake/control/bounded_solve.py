"""Joint limits inside the solve, and the posture task of a redundant arm (beyond the paper).

The paper's robot clips each joint's increment after the solve (:mod:`irb_drake.control.saturation`); a joint
that meets its range then stops while the others go on as if it moved, and the end effector leaves its path.
With ``ik.limit_handling = "in_solve"`` the cycle instead

1. turns each joint's range into bounds on its velocity over the next period, as Drake's differential IK
   does: ``(q_lower - q) / T <= qdot <= (q_upper - q) / T`` (:func:`velocity_bounds`);
2. runs a clamping loop (:func:`clamped_solution`): a joint whose solved velocity leaves its bounds is held at
   the bound and leaves the solve, and the task it no longer does, ``vt - Jt_c qdot_c``, is solved again over
   the free joints, until no free joint leaves its bounds (at most n rounds: a joint once held stays held);
3. scales the whole joint velocity so that no joint exceeds its speed limit (:func:`speed_scale`), which keeps
   the direction of motion, as Drake's QP scales its task velocity.

The posture task (``posture_task``, n > 6): ``qdot = z + Jt^T (Jt Jt^T + lambda^2 I)^-1 (vt - Jt z)`` with
``z = K_c (q_nominal - q)`` (:func:`posture_velocity`), the task's damped solution plus ``z`` moved into the
null space of ``Jt``: Drake's ``nominal_joint_position`` and ``joint_centering_gain``.
"""

from __future__ import annotations

import cython
from cython.cimports.irb_drake.control import layout as L
from cython.cimports.irb_drake.control.linalg import cholesky_upper, damped_solution, damped_system


def posture_velocity(q, settings, z):
    """``z = K_c (q_nominal - q)`` (n,) [rad/s] from the posture fields after the settings record."""
    i: cython.Py_ssize_t
    n = q.shape[0]
    nominal = L.SETTINGS_SIZE + L.field_start(L.NOMINAL_JOINT_POSITIONS, 0, n)
    gains = L.SETTINGS_SIZE + L.field_start(L.JOINT_CENTERING_GAINS, 0, n)
    for i in range(n):
        z[i] = settings[gains + i] * (settings[nominal + i] - q[i])


def posture_solution(G, y, J, z, posture, qdot, x):
    """``qdot`` from the factor ``G`` of the task-space damped system of ``J`` and its right-hand side ``y``
    (:func:`irb_drake.control.linalg.damped_system`), with the posture velocity ``z`` in the null space when
    ``posture`` (the task-space form, n > 6, only): ``y`` becomes ``y - J z`` and ``qdot`` gets ``+ z``.  Without
    ``posture``, the damped solution."""
    i: cython.Py_ssize_t
    k: cython.Py_ssize_t
    n = J.shape[1]
    if posture:
        for k in range(6):
            s = 0.0
            for i in range(n):
                s += J[k, i] * z[i]
            y[k] -= s
    damped_solution(G, y, J, qdot, x)
    if posture:
        for i in range(n):
            qdot[i] += z[i]


def velocity_bounds(q, limits, period_s, lower, upper):
    """Each joint's velocity bounds over the next period from its range, into ``lower``, ``upper`` (n,) [rad/s]: a
    joint outside its range (bad input only) may stay or move back."""
    i: cython.Py_ssize_t
    for i in range(q.shape[0]):
        lower[i] = (min(limits.lower_rad[i], q[i]) - q[i]) / period_s
        upper[i] = (max(limits.upper_rad[i], q[i]) - q[i]) / period_s


def speed_scale(qdot, limits):
    """The largest ``s <= 1`` with ``|s qdot_i| <= qdot_max_i`` for every joint."""
    i: cython.Py_ssize_t
    s = 1.0
    for i in range(qdot.shape[0]):
        if abs(qdot[i]) * s > limits.speed_rad_s[i]:
            s = limits.speed_rad_s[i] / abs(qdot[i])
    return s


def _free_system(Jt, v, q_limited, clamped, lambda2, Jf, r, M, y):
    """The damped system of the free joints: ``Jf`` = ``Jt`` with the held joints' columns zero, the task left to
    them ``r = vt - Jt_c qdot_c``; a held joint's row and column of a joint-space matrix are those of the identity,
    so its solution is 0."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    n = Jt.shape[1]
    for i in range(6):
        r[i] = v[i]
        for j in range(n):
            if clamped[j] > 0.5:
                r[i] -= Jt[i, j] * q_limited[j]
                Jf[i, j] = 0.0
            else:
                Jf[i, j] = Jt[i, j]
    damped_system(Jf, r, lambda2, M, y)
    if M.shape[0] == n:
        for j in range(n):
            if clamped[j] > 0.5:
                M[j, j] = 1.0
                y[j] = 0.0


def clamped_solution(q, Jt, v, z, lambda2, floor2, posture, limits, period_s, qdot, q_limited, work):
    """The clamping loop (the module's docstring): from the solution ``qdot`` (n,) of the damped system of ``Jt``
    (6, n) and ``vt`` (6,), the joint velocity within the range bounds, into ``q_limited`` (n,).

    The free joints' systems are damped by ``lambda2`` (the cycle gives at least ``lambda_max^2``: a joint held
    can leave the others singular where the whole arm was not), or by ``floor2`` where even that leaves them
    singular; ``z``
    (n,) is the posture velocity when ``posture`` (it is zeroed at the held joints).  The held joints are
    marked 1 in the work row ``ROW_CLAMPED``.  Returns whether any joint was held.  ``work`` is the cycle's work
    space; this overwrites its damped system and factor.
    """
    i: cython.Py_ssize_t
    n = q.shape[0]
    m = min(n, L.TASK_SIZE)  # the damped system's size (layout.solve_size)
    lower: cython.double[:] = work[L.WORK_VECTORS, L.ROW_LOWER_BOUND, :n]
    upper: cython.double[:] = work[L.WORK_VECTORS, L.ROW_UPPER_BOUND, :n]
    clamped: cython.double[:] = work[L.WORK_VECTORS, L.ROW_CLAMPED, :n]
    free: cython.double[:] = work[L.WORK_VECTORS, L.ROW_FREE_VELOCITY, :n]
    r: cython.double[:] = work[L.WORK_VECTORS, L.ROW_RESIDUAL, :6]
    y: cython.double[:] = work[L.WORK_VECTORS, L.ROW_RIGHT_HAND_SIDE, :m]
    x: cython.double[:] = work[L.WORK_VECTORS, L.ROW_TASK_SOLUTION, :m]
    Jf: cython.double[:, :] = work[L.WORK_FREE_JACOBIAN, :6, :n]
    M: cython.double[:, :] = work[L.WORK_MATRIX, :m, :m]
    G: cython.double[:, :] = work[L.WORK_FACTOR, :m, :m]
    velocity_bounds(q, limits, period_s, lower, upper)
    held: cython.bint = False
    for i in range(n):
        clamped[i] = 0.0
        q_limited[i] = qdot[i]
    for _ in range(n):  # a joint once held stays held: at most n rounds
        more: cython.bint = False
        for i in range(n):
            if clamped[i] < 0.5 and not (lower[i] <= q_limited[i] <= upper[i]):
                q_limited[i] = min(max(q_limited[i], lower[i]), upper[i])
                clamped[i] = 1.0
                more = True
                if posture:
                    z[i] = 0.0
        if not more:
            break
        held = True
        _free_system(Jt, v, q_limited, clamped, lambda2, Jf, r, M, y)
        ok: cython.bint = cholesky_upper(M, G)
        if not ok:
            _free_system(Jt, v, q_limited, clamped, max(lambda2, floor2), Jf, r, M, y)
            ok = cholesky_upper(M, G)
        if ok:
            posture_solution(G, y, Jf, z, posture, free, x)
        for i in range(n):
            if clamped[i] < 0.5:
                q_limited[i] = free[i] if ok else 0.0
    return held
