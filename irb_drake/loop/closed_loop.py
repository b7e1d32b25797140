"""The closed loop, compiled: one control period, and the batch engine's kernel.

:func:`closed_loop_step` is one control period of the closed loop (the kinematics at the measured ``q``, the
cycle of :mod:`irb_drake.control.cycle`, the servo's saturation); :func:`simulate_runs` runs it for every run
of a block, without the GIL (:mod:`irb_drake.loop.batch` drives it from cases).  The Diagram's systems call the
same compiled functions (:class:`~irb_drake.systems.CartesianTrajectorySource`,
:class:`~irb_drake.systems.DampedLeastSquaresIK`, :class:`~irb_drake.systems.JointIncrementServo`) at the same
sample times ``t_k = k T``, so a run's logs are bitwise the Diagram's.  Sample k holds ``q[k]`` and the command
computed from it, and ``q[k+1] = q[k] + sat(dq[k])`` (see :mod:`irb_drake.sim.builders`).
"""

from __future__ import annotations

import cython
import numpy as np
from cython.cimports.irb_drake.control import layout as L
from cython.cimports.irb_drake.control.cycle import dls_cycle, initial_estimate
from cython.cimports.irb_drake.control.faults import kinematics_point
from cython.cimports.irb_drake.control.feedback import pose_error, spatial_within
from cython.cimports.irb_drake.control.linalg import copy_into
from cython.cimports.irb_drake.control.servo import initial_servo_state, servo_step
from cython.cimports.irb_drake.model.kinematics import closed_form_kinematics
from cython.cimports.irb_drake.model.serial_chain import chain_pose_and_jacobian
from cython.cimports.irb_drake.motion.blended_line import desired_motion_at

from irb_drake.control import layout
from irb_drake.loop.tolerances import (
    ORIENTATION_TOLERANCE_RAD,
    POSITION_TOLERANCE_M,
    REST_RATE_RAD_S,
    REST_SPEED_M_S,
)
from irb_drake.model.arm import Arm


def arm_kinematics(q, arm, p, R, J, work):
    """Pose ``p``, ``R`` and Jacobian ``J`` (6, n) at ``q`` of an :class:`~irb_drake.model.arm.Arm`; ``work`` is the
    cycle's work space (``layout.work_shape(n)``)."""
    n = q.shape[0]
    if arm.closed_form:
        closed_form_kinematics(q, arm.geometry, p, R, J, work[L.WORK_VECTORS, L.ROW_WRIST_CENTRE, :3])
    else:
        chain_pose_and_jacobian(
            q, arm.kinds, arm.fixed, arm.axes, arm.tip, p, R, J, work[L.WORK_AXES, :n, :3], work[L.WORK_ORIGINS, :n, :3]
        )


#: The descent at rest keeps a step that reduces ``|e|^2`` by at least this fraction of what the Jacobian predicts.
DESCENT_FRACTION = 0.1
#: ... trying the whole increment, then half of it, down to this fraction of it.
SMALLEST_DESCENT_STEP = 1.0 / 16.0
_DESCENT_FRACTION = cython.declare(cython.double, DESCENT_FRACTION)
_SMALLEST_DESCENT_STEP = cython.declare(cython.double, SMALLEST_DESCENT_STEP)
_REST_SPEED_M_S = cython.declare(cython.double, REST_SPEED_M_S)
_REST_RATE_RAD_S = cython.declare(cython.double, REST_RATE_RAD_S)
_POSITION_TOLERANCE_M = cython.declare(cython.double, POSITION_TOLERANCE_M)
_ORIENTATION_TOLERANCE_RAD = cython.declare(cython.double, ORIENTATION_TOLERANCE_RAD)


def descend_at_rest(q, p_d, R_d, arm, out, work):
    """The cycle's increment ``dq`` (in ``out``, its result) toward a target at rest, cut to the largest step
    ``a dq``, a = 1, 1/2, ... :data:`SMALLEST_DESCENT_STEP`, that reduces ``f = |e|^2`` by at least
    :data:`DESCENT_FRACTION` of the reduction the Jacobian at ``q`` predicts,
    ``|e|^2 - |e - a J dq|^2`` (Armijo's rule, with the pose error at ``q + a dq`` from the arm's kinematics); zero
    where none does.  Each step then lowers the error, so the arm settles where it can lower it no more (the
    target, or out of reach a local minimum of the error) and holds still there, where the law's own step would
    overshoot and chatter.  ``work`` is the cycle's work space after the cycle (its Jacobian at ``q``)."""
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    n = q.shape[0]
    start = L.field_start(L.JOINT_INCREMENTS, L.RESULT_FIXED_SIZE, n)
    dq: cython.double[:] = out[start : start + n]
    e0: cython.double[:] = out[L.POSE_ERROR : L.POSE_ERROR + 6]
    J: cython.double[:, :] = work[L.WORK_JACOBIAN, :6, :n]
    motion: cython.double[:] = work[L.WORK_VECTORS, L.ROW_TRIAL_MOTION, :6]
    trial: cython.double[:] = work[L.WORK_VECTORS, L.ROW_TRIAL_POINT, :n]
    e: cython.double[:] = work[L.WORK_VECTORS, L.ROW_TRIAL_ERROR, :6]
    p: cython.double[:] = work[L.WORK_VECTORS, L.ROW_POSITION, :3]
    R: cython.double[:, :] = work[L.WORK_ORIENTATION, :3, :3]
    f0 = 0.0
    for i in range(6):
        motion[i] = 0.0
        for j in range(n):
            motion[i] += J[i, j] * dq[j]
        f0 += e0[i] * e0[i]
    a = 1.0
    while a >= _SMALLEST_DESCENT_STEP:
        predicted = f0
        for i in range(6):
            predicted -= (e0[i] - a * motion[i]) * (e0[i] - a * motion[i])
        if predicted > 0.0:
            for j in range(n):
                trial[j] = q[j] + a * dq[j]
            arm_kinematics(trial, arm, p, R, J, work)  # the Jacobian at q is no longer needed
            pose_error(p, R, p_d, R_d, e)
            f = 0.0
            for i in range(6):
                f += e[i] * e[i]
            if f0 - f >= _DESCENT_FRACTION * predicted:
                break
        a *= 0.5
    if a < _SMALLEST_DESCENT_STEP:
        a = 0.0
    if a != 1.0:
        for j in range(n):
            dq[j] *= a


def compiled_cycle(q, p_d, R_d, v_d, est, settings, arm, period_s, est_out, out, work):
    """The controller's cycle at the measured ``q`` (n,) of an :class:`~irb_drake.model.arm.Arm`: kinematics, then
    the law.

    Writes the cycle's result (:data:`~irb_drake.control.layout.RESULT_FIELDS`) into ``out`` and the next estimate into
    ``est_out``.  Faulted joint angles are evaluated at the fault gate's stand-in (the cycle holds still).
    ``work`` is the cycle's work space (``layout.work_shape(n)``).
    """
    n = q.shape[0]
    point: cython.double[:] = work[L.WORK_VECTORS, L.ROW_KINEMATICS_POINT, :n]
    p: cython.double[:] = work[L.WORK_VECTORS, L.ROW_POSITION, :3]
    R: cython.double[:, :] = work[L.WORK_ORIENTATION, :3, :3]
    J: cython.double[:, :] = work[L.WORK_JACOBIAN, :6, :n]
    kinematics_point(q, arm.limits, point)
    arm_kinematics(point, arm, p, R, J, work)
    dls_cycle(q, p, R, J, p_d, R_d, v_d, est, settings, arm.limits, period_s, est_out, out, work)
    # the descent at rest, toward a target not reached (within the tolerances, the feedback and a posture's
    # null-space motion go on as they are); without it, nothing more is read
    if (
        L.settings_record(settings).descent_at_rest
        and out[L.FAULT] == 0.0
        and spatial_within(v_d, _REST_SPEED_M_S, _REST_RATE_RAD_S)
        and not spatial_within(out[L.POSE_ERROR : L.POSE_ERROR + 6], _POSITION_TOLERANCE_M, _ORIENTATION_TOLERANCE_RAD)
    ):
        descend_at_rest(q, p_d, R_d, arm, out, work)


def closed_loop_step(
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
    """One period of the closed loop at the measured ``q`` (n,): the controller's cycle, then the servo.

    Writes :func:`compiled_cycle`'s results and the increment the servo applies, with its limit
    flags (``uint8`` views of boolean arrays), into ``applied``, ``saturated``, ``clamped``, and advances
    the servo's ``servo_state`` (:func:`irb_drake.control.servo.servo_step`); the next measured angles are
    ``q + applied``.
    """
    compiled_cycle(q, p_d, R_d, v_d, est, settings, arm, period_s, est_out, out, work)
    start = L.field_start(L.JOINT_INCREMENTS, L.RESULT_FIXED_SIZE, q.shape[0])
    dq: cython.double[:] = out[start : start + q.shape[0]]
    servo_step(q, dq, servo_settings, servo_state, period_s, arm.limits, applied, saturated, clamped)


@cython.cclass
class BoundCycle:
    """:func:`compiled_cycle` with its constant arguments bound once: the settings, the arm, the period and a work
    space; :meth:`step` takes what changes from cycle to cycle.

    :meth:`step` holds the GIL, so one work space serves every context of the system, from any thread.
    """

    def __init__(self, settings, arm: Arm, period_s):
        n = arm.limits.num_joints
        self.settings = np.array(settings, dtype=float)
        self.arm = arm
        self.period_s = period_s
        self.work = np.empty(layout.work_shape(n))
        self.size = layout.result_size(n)

    def step(self, q, p_d, R_d, v_d, est, values):
        """One cycle at ``q`` (n,): the result, then the updated estimate, into ``values``."""
        compiled_cycle(
            q,
            p_d,
            R_d,
            v_d,
            est,
            self.settings,
            self.arm,
            self.period_s,
            values[self.size :],
            values[: self.size],
            self.work,
        )


# the rows of a run's state (see _simulate_run), one row each
_Q = cython.declare(cython.Py_ssize_t, 0)
_P0 = cython.declare(cython.Py_ssize_t, 1)
_OUT = cython.declare(cython.Py_ssize_t, 2)
_P_D = cython.declare(cython.Py_ssize_t, 3)
_V_D = cython.declare(cython.Py_ssize_t, 4)
_SERVO = cython.declare(cython.Py_ssize_t, 5)
RUN_STATE_ROWS = 6


@cython.cclass
class RunInputs:
    """What each run of a batch starts from, a row a run: the start ``q0`` (runs, n) [rad], the desired line's
    displacement ``dp`` (runs, 3) [m], its ``duration`` and ``blend`` (runs,) [s], the servo's settings
    (runs, k) and its state's size (runs,); each run lasts ``steps`` control periods of ``period_s`` [s]."""

    def __init__(self, q0, dp, duration, blend, servo_settings, servo_size, steps, period_s):
        self.q0 = q0
        self.dp = dp
        self.duration = duration
        self.blend = blend
        self.servo_settings = servo_settings
        self.servo_size = servo_size
        self.steps = steps
        self.period_s = period_s


@cython.cclass
class RunLogs:
    """Where each run's samples go, a row a run, (runs, samples, size): the joint angles ``q``, the desired
    position ``p_d``, the columns ``out_columns`` of the cycle's result (``out``), the estimates sigma5, sigma6
    (``est``), the increment the servo applied and its flags (``applied``, ``saturated``, ``clamped``, ``uint8``).
    A log of one sample a run keeps only the last."""

    def __init__(self, q, p_d, out_columns, out, est, applied, saturated, clamped):
        self.q = q
        self.p_d = p_d
        self.out_columns = out_columns
        self.out = out
        self.est = est
        self.applied = applied
        self.saturated = saturated
        self.clamped = clamped


@cython.cclass
class RunSpace:
    """One run's working memory in a block of runs: its vectors (``state``, the rows ``_Q`` ... ``_SERVO``, each a
    prefix of its row), the estimate and the next one (``estimates``), its desired orientation ``R0`` and the
    cycle's work space."""

    def __init__(self, n, width):
        self.state = np.empty((RUN_STATE_ROWS, width))
        self.estimates = np.empty((2, layout.estimate_size(n)))
        self.R0 = np.empty((3, 3))
        self.work = np.empty(layout.work_shape(n))


def simulate_runs(inputs, logs, arm, settings):
    """Every run of a block of the batch (the rows of ``inputs`` and ``logs``; ``settings`` the law's settings,
    a row a run), without the GIL: :func:`_simulate_run` for each, in one work space."""
    r: cython.Py_ssize_t
    n = inputs.q0.shape[1]
    width = layout.result_size(n)
    for r in range(inputs.servo_size.shape[0]):
        width = max(width, inputs.servo_size[r])
    space: RunSpace = RunSpace(n, width)
    with cython.nogil:
        for r in range(inputs.q0.shape[0]):
            _simulate_run(r, inputs, logs, arm, settings[r], space)


def _simulate_run(r, inputs, logs, arm, settings, space):
    """Run ``r`` of the batch, with the law's ``settings``: the Diagram's sample times, its cycle and its servo."""
    i: cython.Py_ssize_t
    k: cython.Py_ssize_t
    c: cython.Py_ssize_t
    n = inputs.q0.shape[1]
    period_s = inputs.period_s
    q: cython.double[:] = space.state[_Q, :n]
    p0: cython.double[:] = space.state[_P0, :3]
    est: cython.double[:] = space.estimates[0]
    est_out: cython.double[:] = space.estimates[1]
    out: cython.double[:] = space.state[_OUT]  # the cycle writes its result at the start of the row
    p_d: cython.double[:] = space.state[_P_D, :3]
    v_d: cython.double[:] = space.state[_V_D, :6]
    servo_state: cython.double[:] = space.state[_SERVO, : inputs.servo_size[r]]
    J: cython.double[:, :] = space.work[L.WORK_JACOBIAN, :6, :n]
    copy_into(q, inputs.q0[r])
    arm_kinematics(q, arm, p0, space.R0, J, space.work)
    initial_estimate(J, settings, est, space.work)
    initial_servo_state(q, inputs.servo_settings[r], servo_state)
    for k in range(inputs.steps + 1):
        desired_motion_at(k * period_s, p0, inputs.dp[r], inputs.duration[r], inputs.blend[r], p_d, v_d)
        copy_into(logs.q[r, _slot(logs.q.shape[1], k)], q)
        copy_into(logs.p_d[r, _slot(logs.p_d.shape[1], k)], p_d)
        a = _slot(logs.applied.shape[1], k)
        closed_loop_step(
            q,
            p_d,
            space.R0,
            v_d,
            est,
            settings,
            arm,
            period_s,
            est_out,
            out,
            logs.applied[r, a],
            logs.saturated[r, _slot(logs.saturated.shape[1], k)],
            logs.clamped[r, _slot(logs.clamped.shape[1], k)],
            inputs.servo_settings[r],
            servo_state,
            space.work,
        )
        kept = _slot(logs.out.shape[1], k)
        for c in range(logs.out_columns.shape[0]):  # only the columns the recorded signals read
            logs.out[r, kept, c] = out[logs.out_columns[c]]
        copy_into(logs.est[r, _slot(logs.est.shape[1], k)], est_out[L.SIGMA5 : L.SIGMA6 + 1])
        for i in range(n):
            q[i] = q[i] + logs.applied[r, a, i]
        copy_into(est, est_out)


def _slot(kept, k):
    """Where sample ``k`` goes in a log that keeps ``kept`` samples per run: its own row, or row 0 of a log
    not kept (one sample deep, overwritten)."""
    return k if kept > 1 else 0


def _jacobians(q, arm, J, work):
    k: cython.Py_ssize_t
    p: cython.double[:] = work[L.WORK_VECTORS, L.ROW_POSITION, :3]
    R: cython.double[:, :] = work[L.WORK_ORIENTATION, :3, :3]
    for k in range(q.shape[0]):
        arm_kinematics(q[k], arm, p, R, J[k], work)


def arm_jacobians(arm: Arm, q: np.ndarray) -> np.ndarray:
    """The Jacobians (..., 6, n) of the arm at joint angles ``q`` (..., n)."""
    q = np.asarray(q, dtype=float)
    flat = np.ascontiguousarray(q.reshape(-1, q.shape[-1]))
    J = np.empty((flat.shape[0], 6, flat.shape[1]))
    _jacobians(flat, arm, J, np.empty(layout.work_shape(flat.shape[1])))
    return J.reshape(*q.shape[:-1], 6, q.shape[-1])
