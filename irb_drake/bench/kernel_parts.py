"""Timing loops of the closed-loop step's parts, compiled with the engine: where a period's time goes.

Each loop runs one part of :func:`irb_drake.loop.closed_loop.closed_loop_step` over the configurations
of a run, ``repeats`` times, without the GIL and without Python between calls, as the batch engine
runs it (``scripts/kernel_profile.py`` prints the table).
"""

from __future__ import annotations

import cython
from cython.cimports.irb_drake.control import layout as L
from cython.cimports.irb_drake.control.cycle import dls_cycle
from cython.cimports.irb_drake.control.estimator import estimate_step
from cython.cimports.irb_drake.control.faults import input_fault, kinematics_point
from cython.cimports.irb_drake.control.linalg import cholesky_upper, damped_solution, damped_system
from cython.cimports.irb_drake.control.servo import servo_step
from cython.cimports.irb_drake.control.weighting import weighted_copy, weighting_direction
from cython.cimports.irb_drake.loop.closed_loop import arm_kinematics, closed_loop_step
from cython.cimports.irb_drake.motion.blended_line import desired_motion_at


def time_kinematics(repeats, q, arm, work):
    """Pose and Jacobian at each ``q`` (n,) (with the fault gate's stand-in check)."""
    _r: cython.Py_ssize_t
    k: cython.Py_ssize_t
    n = q.shape[1]
    point: cython.double[:] = work[L.WORK_VECTORS, L.ROW_KINEMATICS_POINT, :n]
    p: cython.double[:] = work[L.WORK_VECTORS, L.ROW_POSITION, :3]
    R: cython.double[:, :] = work[L.WORK_ORIENTATION, :3, :3]
    J: cython.double[:, :] = work[L.WORK_JACOBIAN, :6, :n]
    with cython.nogil:
        for _r in range(repeats):
            for k in range(q.shape[0]):
                kinematics_point(q[k], arm.limits, point)
                arm_kinematics(point, arm, p, R, J, work)


def time_fault_gate(repeats, q, p_d, R_d, v_d, limits):
    """The input fault gate; returns the sum of its codes (so that nothing is optimised away)."""
    _r: cython.Py_ssize_t
    k: cython.Py_ssize_t
    codes: cython.long = 0
    with cython.nogil:
        for _r in range(repeats):
            for k in range(q.shape[0]):
                codes += input_fault(q[k], p_d[k], R_d, v_d[k], limits)
    return codes


def time_weighting(repeats, J, est, settings, work):
    """The weighting direction and ``W J``."""
    _r: cython.Py_ssize_t
    k: cython.Py_ssize_t
    n = J.shape[2]
    d: cython.double[:] = work[L.WORK_VECTORS, L.ROW_TASK_VELOCITY, :6]
    Jt: cython.double[:, :] = work[L.WORK_WEIGHTED_JACOBIAN, :6, :n]
    record = L.settings_record(settings)
    with cython.nogil:
        for _r in range(repeats):
            for k in range(J.shape[0]):
                weighting_direction(J[k], est[k], record, d)
                weighted_copy(d, 0.5, J[k], Jt)


def time_factored(repeats, J, v_d, est, work, estimates):
    """The damped system and its Cholesky factor, then the DLS solution (two triangular solves) or, with
    ``estimates``, one inverse-iteration step of both estimates on the factor."""
    _r: cython.Py_ssize_t
    k: cython.Py_ssize_t
    n = J.shape[2]
    M: cython.double[:, :] = work[L.WORK_MATRIX, :n, :n]
    G: cython.double[:, :] = work[L.WORK_FACTOR, :n, :n]
    y: cython.double[:] = work[L.WORK_VECTORS, L.ROW_RIGHT_HAND_SIDE, :n]
    x: cython.double[:] = work[L.WORK_VECTORS, L.ROW_TASK_SOLUTION, :n]
    qdot: cython.double[:] = work[L.WORK_VECTORS, L.ROW_STEP, :n]
    fresh: cython.double[:] = work[L.WORK_VECTORS, L.ROW_FRESH_ESTIMATE, : est.shape[1]]
    iteration: cython.double[:, :] = work[L.WORK_ESTIMATOR, :4, :n]
    with cython.nogil:
        for _r in range(repeats):
            for k in range(J.shape[0]):
                damped_system(J[k], v_d[k], 1e-3, M, y)
                cholesky_upper(M, G)
                if estimates:
                    estimate_step(G, est[k], 1e-3, True, fresh, iteration)
                else:
                    damped_solution(G, y, J[k], qdot, x)


def time_law(repeats, q, p, R, J, p_d, R_d, v_d, est, settings, limits, period_s, est_out, out, work):
    """The whole law, :func:`~irb_drake.control.cycle.dls_cycle`, at given kinematics."""
    _r: cython.Py_ssize_t
    k: cython.Py_ssize_t
    with cython.nogil:
        for _r in range(repeats):
            for k in range(q.shape[0]):
                dls_cycle(
                    q[k], p[k], R[k], J[k], p_d[k], R_d, v_d[k], est[k], settings, limits, period_s, est_out, out, work
                )


def time_servo(repeats, q, dq, servo_settings, state, period_s, limits, applied, saturated, clamped):
    """The servo's step (its model and the limits)."""
    _r: cython.Py_ssize_t
    k: cython.Py_ssize_t
    with cython.nogil:
        for _r in range(repeats):
            for k in range(q.shape[0]):
                servo_step(q[k], dq[k], servo_settings, state, period_s, limits, applied, saturated, clamped)


def time_desired_motion(repeats, samples, p0, dp, duration_s, blend_s, period_s, p_d, v_d):
    """The desired path at each sample time."""
    _r: cython.Py_ssize_t
    k: cython.Py_ssize_t
    with cython.nogil:
        for _r in range(repeats):
            for k in range(samples):
                desired_motion_at(k * period_s, p0, dp, duration_s, blend_s, p_d, v_d)


def time_step(
    repeats,
    q,
    p_d,
    R_d,
    v_d,
    est,
    settings,
    arm,
    period_s,
    est_out,
    out,
    applied,
    saturated,
    clamped,
    servo_settings,
    servo_state,
    work,
):
    """The whole closed-loop step: kinematics, law, servo."""
    _r: cython.Py_ssize_t
    k: cython.Py_ssize_t
    with cython.nogil:
        for _r in range(repeats):
            for k in range(q.shape[0]):
                closed_loop_step(
                    q[k],
                    p_d[k],
                    R_d,
                    v_d[k],
                    est[k],
                    settings,
                    arm,
                    period_s,
                    est_out,
                    out,
                    applied,
                    saturated,
                    clamped,
                    servo_settings,
                    servo_state,
                    work,
                )
