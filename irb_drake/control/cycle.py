"""One control cycle of the damped least-squares inverse kinematics (``docs/method.md`` sections 3-6): the weight,
the damping and the feedback shaping from the estimate, the weighted task, the damped solve by Cholesky, one
inverse-iteration step of the estimates on the same factor, and the increment within the limits.  The steps,
the fallback and the fault gate are set out in ``docs/architecture.md`` ("One control cycle").
"""

from __future__ import annotations

import cython
import numpy as np
from cython.cimports.irb_drake.control import layout as L
from cython.cimports.irb_drake.control.bounded_solve import (
    clamped_solution,
    posture_solution,
    posture_velocity,
    speed_scale,
)
from cython.cimports.irb_drake.control.damping import damping_squared
from cython.cimports.irb_drake.control.estimator import (
    estimate_and_direction_from_svd,
    estimate_from_svd,
    estimate_step,
)
from cython.cimports.irb_drake.control.faults import input_fault, kinematics_point
from cython.cimports.irb_drake.control.feedback import feedback_shaping, pose_error, singular_direction_feedback
from cython.cimports.irb_drake.control.linalg import cholesky_upper, copy_into, damped_system
from cython.cimports.irb_drake.control.saturation import saturate_joint
from cython.cimports.irb_drake.control.weighting import (
    weight_vector,
    weighted_copy,
    weighting_direction,
    wrist_weight,
)
from cython.cimports.irb_drake.libm import sqrt

from irb_drake.control import layout
from irb_drake.model.joint_limits import joint_limits

#: Smallest damping [Jacobian units] of a repeated cycle (the fallback).
FALLBACK_DAMPING = 1e-3
#: A DLS joint velocity above this multiple of a joint's speed limit makes the cycle check its damping.
RETRY_SPEED_RATIO = 10.0
# the same values, as C constants of the compiled cycle
_FALLBACK_DAMPING = cython.declare(cython.double, FALLBACK_DAMPING)
_RETRY_SPEED_RATIO = cython.declare(cython.double, RETRY_SPEED_RATIO)


def initial_estimate(J, settings, est_out, work):
    """The estimate at t = 0: a full SVD of the weighted Jacobian ``W J`` (6, n) into ``est_out``.

    The weight depends on sigma6 of the weighted Jacobian itself; it is taken from the
    unweighted sigma6 (exact for the DLS scheme, and for WDLS whenever the start lies
    outside the singular region).  The singular direction is that of the same SVD.  ``work`` is the
    cycle's work space (``layout.work_shape(n)``).
    """
    n = J.shape[1]
    exact: cython.double[:] = work[L.WORK_VECTORS, L.ROW_EXACT_ESTIMATE, : est_out.shape[0]]
    d: cython.double[:] = work[L.WORK_VECTORS, L.ROW_TASK_VELOCITY, :6]
    estimate_and_direction_from_svd(J, exact, d, work[L.WORK_SVD : L.WORK_SVD + 3])
    record = L.settings_record(settings)
    w = wrist_weight(exact[L.SIGMA6], record.epsilon, record.w_min)
    if record.weighting != L.SINGULAR_DIRECTION_WEIGHTING:
        weighting_direction(J, exact, record, d)  # the wrist normal, or none: reads no estimate
    Jt: cython.double[:, :] = work[L.WORK_WEIGHTED_JACOBIAN, :6, :n]
    weighted_copy(d, w, J, Jt)
    estimate_from_svd(Jt, est_out, work[L.WORK_SVD : L.WORK_SVD + 3])


def dls_cycle(q, p, R, J, p_d, R_d, v_d, est, settings, limits, period_s, est_out, out, work):
    """One cycle: joint increments and diagnostics into ``out``, the next estimate into ``est_out``.

    Shapes for an arm of ``n`` joints: ``q`` (n,); ``p`` (3,), ``R`` (3, 3), ``J`` (6, n) at ``q``;
    ``p_d`` (3,), ``R_d`` (3, 3), ``v_d`` (6,); ``est``, ``est_out`` (``layout.estimate_size(n)``,); ``settings``
    (``layout.SETTINGS_SIZE``,); ``limits`` a :class:`~irb_drake.model.joint_limits.JointLimits`; ``out``, the
    cycle's result (``layout.result_size(n)``,: :data:`~irb_drake.control.layout.RESULT_FIELDS`); ``work``
    (``layout.work_shape(n)``), the work space, whose values in and out mean nothing.
    """
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    n = q.shape[0]
    m = (est.shape[0] - L.ESTIMATE_FIXED_SIZE) // 2  # the damped system's size: the estimate holds two vectors of m
    record = L.settings_record(settings)
    eps, lam_max = record.epsilon, record.lambda_max
    gain = record.feedback_gain
    track5 = record.track_sigma5
    shaping = record.gain_shaping
    constant = record.constant_damping
    exact = record.exact_svd
    start = L.field_start(L.JOINT_INCREMENTS, L.RESULT_FIXED_SIZE, n)
    dq: cython.double[:] = out[start : start + n]
    start = L.field_start(L.SOLVED_JOINT_VELOCITY, L.RESULT_FIXED_SIZE, n)
    qdot: cython.double[:] = out[start : start + n]
    start = L.field_start(L.COMMAND_LIMITED, L.RESULT_FIXED_SIZE, n)
    limited: cython.double[:] = out[start : start + n]
    e: cython.double[:] = out[L.POSE_ERROR : L.POSE_ERROR + 6]
    d: cython.double[:] = out[L.WEIGHTING_DIRECTION : L.WEIGHTING_DIRECTION + 6]

    # eq. 24 at the estimate held in the state
    sigma_hat = est[L.SIGMA6]
    w = wrist_weight(sigma_hat, eps, record.w_min)
    out[L.WRIST_WEIGHT] = w

    fault = input_fault(q, p_d, R_d, v_d, limits)
    out[L.FAULT] = fault
    if fault != 0:  # hold still, hold the estimate, zero errors
        for i in range(n):
            dq[i] = 0.0
            qdot[i] = 0.0
            limited[i] = 0.0
        for i in range(6):
            e[i] = 0.0
            d[i] = 0.0
        out[L.DAMPING] = sqrt(damping_squared(sigma_hat, eps, lam_max, constant))
        out[L.FEEDBACK_SHAPING] = feedback_shaping(sigma_hat, eps, shaping)
        out[L.ESTIMATE_CROSSING] = 0.0
        out[L.DAMPING_FALLBACK] = 0.0
        copy_into(est_out, est)
        return

    # the weighted task Jt = W J (eq. 23)
    weighting_direction(J, est, record, d)
    Jt: cython.double[:, :] = work[L.WORK_WEIGHTED_JACOBIAN, :6, :n]
    weighted_copy(d, w, J, Jt)
    exact_estimate: cython.double[:] = work[L.WORK_VECTORS, L.ROW_EXACT_ESTIMATE, : est.shape[0]]
    if exact:  # baseline: the laws use the exact sigma6 of this cycle's W J
        estimate_from_svd(Jt, exact_estimate, work[L.WORK_SVD : L.WORK_SVD + 3])
        sigma_hat = exact_estimate[L.SIGMA6]

    # eqs. 10 and 27
    lambda2 = damping_squared(sigma_hat, eps, lam_max, constant)
    rho = feedback_shaping(sigma_hat, eps, shaping)
    out[L.FEEDBACK_SHAPING] = rho

    # vt = W (v_d + rho K e) (eqs. 25-26), or rho along the singular directions only
    pose_error(p, R, p_d, R_d, e)
    v: cython.double[:] = work[L.WORK_VECTORS, L.ROW_TASK_VELOCITY, :6]
    for i in range(6):
        v[i] = v_d[i] if record.shape_singular_directions else v_d[i] + rho * gain * e[i]
    weight_vector(d, w, v)
    if record.shape_singular_directions:
        c: cython.double[:] = work[L.WORK_VECTORS, L.ROW_CORRECTION, :6]
        u6: cython.double[:] = work[L.WORK_VECTORS, L.ROW_RESIDUAL, :6]
        u5: cython.double[:] = work[L.WORK_VECTORS, L.ROW_SECOND_DIRECTION, :6]
        escape = limits.speed_rad_s[0]
        for i in range(n):
            escape = min(escape, limits.speed_rad_s[i])
        for i in range(6):
            c[i] = gain * e[i]
        weight_vector(d, w, c)
        if exact:
            singular_direction_feedback(Jt, exact_estimate, eps, lam_max, escape, shaping, track5, c, u6, u5)
        else:
            singular_direction_feedback(Jt, est, eps, lam_max, escape, shaping, track5, c, u6, u5)
        for i in range(6):
            v[i] += c[i]

    # the posture task of a redundant arm: z = K_c (q_nominal - q), moved into the null space of Jt
    posture: cython.bint = record.posture_task and n > m
    z: cython.double[:] = work[L.WORK_VECTORS, L.ROW_POSTURE, :n]
    if posture:
        posture_velocity(q, settings, z)

    # (Jt^T Jt + lambda^2 I) qdot = Jt^T vt by Cholesky, and one inverse-iteration step sharing G
    M: cython.double[:, :] = work[L.WORK_MATRIX, :m, :m]
    G: cython.double[:, :] = work[L.WORK_FACTOR, :m, :m]
    y: cython.double[:] = work[L.WORK_VECTORS, L.ROW_RIGHT_HAND_SIDE, :m]
    x: cython.double[:] = work[L.WORK_VECTORS, L.ROW_TASK_SOLUTION, :m]
    iteration: cython.double[:, :] = work[L.WORK_ESTIMATOR, :4, :m]
    damped_system(Jt, v, lambda2, M, y)
    ok: cython.bint = cholesky_upper(M, G)
    fresh: cython.double[:] = work[L.WORK_VECTORS, L.ROW_FRESH_ESTIMATE, : est.shape[0]]
    crossed: cython.bint = False
    too_fast: cython.bint = True
    if ok:
        posture_solution(G, y, Jt, z, posture, qdot, x)
        crossed = estimate_step(G, est, lambda2, track5, fresh, iteration)
        too_fast = False
        for i in range(n):
            if not abs(qdot[i]) / limits.speed_rad_s[i] <= _RETRY_SPEED_RATIO:
                too_fast = True

    # the fallback: repeat with more damping
    fallback: cython.bint = (not ok) or (
        too_fast and damping_squared(fresh[L.SIGMA6], eps, lam_max, constant) > lambda2
    )
    if fallback:
        floor = _FALLBACK_DAMPING * _FALLBACK_DAMPING
        if ok:
            lambda2 = max(damping_squared(fresh[L.SIGMA6], eps, lam_max, constant), floor)
        else:
            lambda2 = max(lam_max * lam_max, floor)
        damped_system(Jt, v, lambda2, M, y)
        if cholesky_upper(M, G):
            posture_solution(G, y, Jt, z, posture, qdot, x)
        else:  # no solution: stand still; an identity factor keeps the estimate finite
            for i in range(n):
                qdot[i] = 0.0
            for i in range(m):
                for j in range(m):
                    G[i, j] = 1.0 if i == j else 0.0
        crossed_again: cython.bint = estimate_step(G, fresh if ok else est, lambda2, track5, est_out, iteration)
        crossed = (crossed != crossed_again) if ok else crossed_again
    else:
        copy_into(est_out, fresh)
    if exact:
        copy_into(est_out, exact_estimate)

    # the increment, within the speed limits and the joint range: clipped per joint (the paper), or limited in the
    # solve (irb_drake.control.bounded_solve) and then clipped, which changes nothing but rounding
    speed_saturated: cython.bint
    range_clamped: cython.bint
    solved: cython.double[:] = qdot
    held: cython.bint = False
    if record.limits_in_solve:
        solved = work[L.WORK_VECTORS, L.ROW_LIMITED_VELOCITY, :n]
        held = clamped_solution(
            q,
            Jt,
            v,
            z,
            max(lambda2, lam_max * lam_max),
            _FALLBACK_DAMPING * _FALLBACK_DAMPING,
            posture,
            limits,
            period_s,
            qdot,
            solved,
            work,
        )
        scale = speed_scale(solved, limits)
        for i in range(n):
            solved[i] *= scale
    for i in range(n):
        dq[i], speed_saturated, range_clamped = saturate_joint(
            q[i], solved[i] * period_s, limits.speed_rad_s[i] * period_s, limits.lower_rad[i], limits.upper_rad[i]
        )
        limited[i] = 1.0 if (speed_saturated or range_clamped) else 0.0
        if held and work[L.WORK_VECTORS, L.ROW_CLAMPED, i] > 0.5:
            limited[i] = 1.0
    out[L.DAMPING] = sqrt(lambda2)
    out[L.ESTIMATE_CROSSING] = 1.0 if crossed else 0.0
    out[L.DAMPING_FALLBACK] = 1.0 if fallback else 0.0


class IKCycle:
    """What one cycle computed, for one arm of ``n`` joints: a view of ``dls_cycle``'s result vector and the
    updated estimate, read by field name.

    ``cycle.damping``, ``cycle.joint_increments``, ...: every field of
    :data:`~irb_drake.control.layout.RESULT_FIELDS` (a flag a bool, the fault mask an int, a field of one value a
    float, else an array), read from the vector when asked for; ``joint_velocity_command`` (n,) is
    ``joint_increments / T`` [rad/s]; ``estimate`` is the updated estimate vector
    (:data:`~irb_drake.control.layout.ESTIMATE_FIELDS`), which belongs to ``W J(q)``.
    """

    __slots__ = ("_n", "_period_s", "estimate", "result")

    #: The fields, in the order :meth:`as_dict` gives them.
    FIELDS = (*(name for name, _, _, _ in layout.RESULT_FIELDS), "joint_velocity_command", "estimate")

    def __init__(self, result: np.ndarray, estimate: np.ndarray, n: int, period_s: float):
        self.result = result
        """(``layout.result_size(n)``,) the result vector of :func:`dls_cycle`."""
        self.estimate = estimate
        self._n = n
        self._period_s = period_s

    def __getattr__(self, name: str):
        if name == "joint_velocity_command":
            return self.joint_increments / self._period_s
        if name in layout.result_slices(self._n):
            return layout.read_field(layout.RESULT_FIELDS, name, self.result, self._n)
        raise AttributeError(f"a cycle has no field {name!r}; its fields: {', '.join(self.FIELDS)}")

    def as_dict(self) -> dict:
        """Every field by name."""
        return {name: getattr(self, name) for name in self.FIELDS}


def start_estimate(q_rad: np.ndarray, settings: np.ndarray, model) -> np.ndarray:
    """The estimate at t = 0 (:func:`initial_estimate`) at the measured ``q`` of a kinematic ``model``.

    Joint angles that the fault gate refuses are replaced by its stand-in first, so the start never
    fails; the first cycle then reports the fault and holds this estimate while it lasts.
    """
    q = np.array(q_rad, dtype=float)
    point = np.empty_like(q)
    kinematics_point(q, joint_limits(model), point)
    _, _, J = model.pose_and_jacobian(point)
    est = np.empty(layout.estimate_size(model.num_joints))
    initial_estimate(np.asarray(J, dtype=float), settings, est, np.empty(layout.work_shape(model.num_joints)))
    return est
