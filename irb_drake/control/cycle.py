"""One control cycle of the damped least-squares inverse kinematics (``docs/method.md`` sections 3-6).

At the measured joint angles ``q``, with the pose ``(p, R)`` and Jacobian ``J``
that the kinematic model computed there, the desired pose ``(p_d, R_d)`` and
velocity ``v_d``, and the previous singular-value estimate:

1. from ``sigma6_hat``: the weight ``w`` (eq. 24), the damping ``lambda^2``
   (eq. 10) and the feedback shaping ``rho`` (eq. 27);
2. the weighted task ``Jt = W J``, ``vt = W (v_d + rho K e)`` (eqs. 19, 23, 25, 26),
   with ``W = I - (1 - w) d d^T`` along the direction ``ik.weighting`` chooses
   (:mod:`irb_drake.control.weighting`);
3. ``(Jt^T Jt + lambda^2 I) qdot = Jt^T vt`` by Cholesky (eqs. 4, 20, 28-30), or for a
   redundant arm (n > 6) its task-space form ``(Jt Jt^T + lambda^2 I) y = vt``,
   ``qdot = Jt^T y`` (:mod:`irb_drake.control.linalg`);
4. one inverse-iteration step of the estimates on the same factor, with the
   swap on a crossing (eqs. 11-17, 31-33);
5. the increment ``T qdot``, limited to the speed limits and the joint range.

Baselines: ``CONSTANT_DAMPING`` uses ``lambda_max`` throughout, and
``EXACT_SVD`` takes sigma6 and the next estimate from a full SVD of ``Jt``.

Fallback (``FALLBACK``): the estimate can lag the truth, so that
``sigma6_hat >= epsilon`` gives ``lambda = 0`` while ``J`` is singular.  The cycle
is then repeated with more damping, when either (a) the normal matrix is not
numerically positive definite: ``lambda = max(lambda_max, FALLBACK_DAMPING)``;
or (b) the DLS joint velocity exceeds ``RETRY_SPEED_RATIO`` times a joint's
speed limit while this cycle's own inverse-iteration step gives an estimate
that asks for more damping than was used: ``lambda`` from that fresher estimate
(at least ``FALLBACK_DAMPING``), whose iteration then continues on the repeated
factorisation.  Neither happens on the paper's trajectories.

Faults (``FAULT``, :mod:`irb_drake.control.faults`): non-finite or absurd
inputs give zero increments, the estimate held, zero errors and the bit mask.
"""

from __future__ import annotations

import cython
import numpy as np
from cython.cimports.irb_drake.control import layout as L
from cython.cimports.irb_drake.control.damping import damping_squared
from cython.cimports.irb_drake.control.estimator import (
    estimate_and_direction_from_svd,
    estimate_from_svd,
    estimate_step,
)
from cython.cimports.irb_drake.control.faults import input_fault, kinematics_point
from cython.cimports.irb_drake.control.feedback import feedback_shaping, pose_error
from cython.cimports.irb_drake.control.linalg import cholesky_upper, copy_into, damped_solution, damped_system
from cython.cimports.irb_drake.control.saturation import saturate_joint
from cython.cimports.irb_drake.control.weighting import (
    weight_vector,
    weighted_copy,
    weighting_direction,
    wrist_weight,
)
from cython.cimports.libc.math import sqrt

from irb_drake.control import layout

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


def dls_cycle(q, p, R, J, p_d, R_d, v_d, est, settings, lower, upper, speed, period_s, est_out, out, work):
    """One cycle: joint increments and diagnostics into ``out``, the next estimate into ``est_out``.

    Shapes for an arm of ``n`` joints: ``q`` (n,); ``p`` (3,), ``R`` (3, 3), ``J`` (6, n) at ``q``;
    ``p_d`` (3,), ``R_d`` (3, 3), ``v_d`` (6,); ``est``, ``est_out`` (``layout.estimate_size(n)``,); ``settings``
    (``layout.SETTINGS_SIZE``,); limits (n,) [rad, rad/s]; ``out`` (``layout.output_size(n)``,); ``work``
    (``layout.work_shape(n)``), the work space, whose values in and out mean nothing.
    """
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    n = q.shape[0]
    m = est.shape[0] // 2 - 1  # the damped system's size (layout.solve_size)
    record = L.settings_record(settings)
    eps, lam_max = record.epsilon, record.lambda_max
    gain = record.feedback_gain
    track5 = record.track_sigma5
    shaping = record.gain_shaping
    constant = record.constant_damping
    exact = record.exact_svd
    dq: cython.double[:] = out[0:n]
    qdot: cython.double[:] = out[n : 2 * n]
    limited: cython.double[:] = out[2 * n : 3 * n]
    e: cython.double[:] = out[3 * n : 3 * n + 6]
    scalars = 3 * n + 6
    d: cython.double[:] = out[scalars + L.SCALARS : scalars + L.SCALARS + 6]

    # eq. 24 at the estimate held in the state
    sigma_hat = est[L.SIGMA6]
    w = wrist_weight(sigma_hat, eps, record.w_min)
    out[scalars + L.WRIST_WEIGHT] = w

    fault = input_fault(q, p_d, R_d, v_d, lower, upper)
    out[scalars + L.FAULT] = fault
    if fault != 0:  # hold still, hold the estimate, zero errors
        for i in range(n):
            dq[i] = 0.0
            qdot[i] = 0.0
            limited[i] = 0.0
        for i in range(6):
            e[i] = 0.0
            d[i] = 0.0
        out[scalars + L.DAMPING] = sqrt(damping_squared(sigma_hat, eps, lam_max, constant))
        out[scalars + L.FEEDBACK_SHAPING] = feedback_shaping(sigma_hat, eps, shaping)
        out[scalars + L.CROSSED] = 0.0
        out[scalars + L.FALLBACK] = 0.0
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
    out[scalars + L.FEEDBACK_SHAPING] = rho

    # vt = W (v_d + rho K e) (eqs. 25-26)
    pose_error(p, R, p_d, R_d, e)
    v: cython.double[:] = work[L.WORK_VECTORS, L.ROW_TASK_VELOCITY, :6]
    for i in range(6):
        v[i] = v_d[i] + rho * gain * e[i]
    weight_vector(d, w, v)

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
        damped_solution(G, y, Jt, qdot, x)
        crossed = estimate_step(G, est, lambda2, track5, fresh, iteration)
        too_fast = False
        for i in range(n):
            if not abs(qdot[i]) / speed[i] <= _RETRY_SPEED_RATIO:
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
            damped_solution(G, y, Jt, qdot, x)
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

    # the increment, within the speed limits and the joint range
    speed_saturated: cython.bint
    range_clamped: cython.bint
    for i in range(n):
        dq[i], speed_saturated, range_clamped = saturate_joint(
            q[i], qdot[i] * period_s, speed[i] * period_s, lower[i], upper[i]
        )
        limited[i] = 1.0 if (speed_saturated or range_clamped) else 0.0
    out[scalars + L.DAMPING] = sqrt(lambda2)
    out[scalars + L.CROSSED] = 1.0 if crossed else 0.0
    out[scalars + L.FALLBACK] = 1.0 if fallback else 0.0


class IKCycle:
    """What one cycle computed, for one arm of ``n`` joints: a view of ``dls_cycle``'s output vector.

    The fields are read from the vector when asked for (each output port of the LeafSystem asks
    for one), so making the view costs nothing.
    """

    __slots__ = ("_n", "_period_s", "estimate", "outputs")

    #: The fields, in the order :meth:`as_dict` gives them.
    FIELDS = (
        "joint_increments_rad", "joint_velocity_rad_s", "dls_joint_velocity_rad_s", "command_limited", "damping",
        "wrist_weight", "feedback_shaping", "pose_error", "estimate", "crossed", "damping_fallback", "fault",
        "weighting_direction",
    )  # fmt: skip

    def __init__(self, out: np.ndarray, estimate: np.ndarray, n: int, period_s: float):
        self.outputs = out
        """(``layout.output_size(n)``,) the output vector of :func:`dls_cycle` (:mod:`irb_drake.control.layout`)."""
        self.estimate = estimate
        """(2 + 2m,) the updated estimate, of the singular values of W J(q) (:mod:`irb_drake.control.layout`)."""
        self._n = n
        self._period_s = period_s

    def as_dict(self) -> dict:
        """Every field by name."""
        return {name: getattr(self, name) for name in self.FIELDS}

    def _scalar(self, name: int) -> float:
        return float(self.outputs[layout.scalar_index(self._n, name)])

    @property
    def joint_increments_rad(self) -> np.ndarray:
        """(n,) increments to command [rad], within the limits."""
        return self.outputs[layout.dq_slice(self._n)]

    @property
    def joint_velocity_rad_s(self) -> np.ndarray:
        """(n,) joint_increments / T [rad/s]."""
        return self.joint_increments_rad / self._period_s

    @property
    def dls_joint_velocity_rad_s(self) -> np.ndarray:
        """(n,) the DLS solution before limiting [rad/s]."""
        return self.outputs[layout.qdot_slice(self._n)]

    @property
    def command_limited(self) -> np.ndarray:
        """(n,) bool: the limits changed this joint's increment."""
        return self.outputs[layout.limited_slice(self._n)] > 0.5

    @property
    def pose_error(self) -> np.ndarray:
        """(6,) e = [e_t (m); e_o (rad)]."""
        return self.outputs[layout.error_slice(self._n)]

    @property
    def damping(self) -> float:
        """lambda actually used."""
        return self._scalar(layout.DAMPING)

    @property
    def wrist_weight(self) -> float:
        """w of eq. 24."""
        return self._scalar(layout.WRIST_WEIGHT)

    @property
    def feedback_shaping(self) -> float:
        """rho of eq. 27."""
        return self._scalar(layout.FEEDBACK_SHAPING)

    @property
    def crossed(self) -> bool:
        """sigma5/sigma6 estimates swapped this cycle."""
        return self._scalar(layout.CROSSED) > 0.5

    @property
    def damping_fallback(self) -> bool:
        """The cycle was repeated with more damping."""
        return self._scalar(layout.FALLBACK) > 0.5

    @property
    def fault(self) -> int:
        """Input fault bit mask (irb_drake.control.faults), 0 when the inputs are fine."""
        return int(self._scalar(layout.FAULT))

    @property
    def weighting_direction(self) -> np.ndarray:
        """(6,) unit d of W = I - (1 - w) d d^T, zero without weighting."""
        return self.outputs[layout.direction_slice(self._n)]


def start_estimate(q_rad: np.ndarray, settings: np.ndarray, model) -> np.ndarray:
    """The estimate at t = 0 (:func:`initial_estimate`) at the measured ``q`` of a kinematic ``model``.

    Joint angles that the fault gate refuses are replaced by its stand-in first, so the start never
    fails; the first cycle then reports the fault and holds this estimate while it lasts.
    """
    q = np.array(q_rad, dtype=float)
    point = np.empty_like(q)
    kinematics_point(q, model.lower_limits_rad, model.upper_limits_rad, point)
    _, _, J = model.pose_and_jacobian(point)
    est = np.empty(layout.estimate_size(model.num_joints))
    initial_estimate(np.asarray(J, dtype=float), settings, est, np.empty(layout.work_shape(model.num_joints)))
    return est


def ik_cycle(
    q_rad: np.ndarray,
    p_d_m: np.ndarray,
    R_d: np.ndarray,
    v_d: np.ndarray,
    estimate: np.ndarray,
    settings: np.ndarray,
    model,
    period_s: float,
    *,
    out: np.ndarray | None = None,
    estimate_out: np.ndarray | None = None,
    work: np.ndarray | None = None,
) -> IKCycle:
    """One cycle of :func:`dls_cycle` at ``q`` for a ``model`` (a :class:`~irb_drake.model.kinematics.KinematicModel`).

    Parameters
    ----------
    q_rad : (n,) measured joint angles [rad].
    p_d_m, R_d, v_d : desired position (3,) [m], orientation (3, 3) and spatial velocity (6,)
        [m/s; rad/s] of the end-effector frame, base frame.
    estimate : (2 + 2n,) the estimate of the previous cycle.
    settings : (``layout.SETTINGS_SIZE``,) from :meth:`irb_drake.io.parameters.IKParameters.cycle_settings`.
    period_s : control period T [s].
    out, estimate_out : writable float vectors to write the outputs and the updated estimate into
        (new arrays when not given); :attr:`IKCycle.outputs` and :attr:`IKCycle.estimate` are these vectors.
    work : the cycle's work space (``layout.work_shape(n)``), allocated here when not given.
    """
    n = model.num_joints
    q = np.asarray(q_rad, dtype=float)
    point = np.empty(n)
    kinematics_point(q, model.lower_limits_rad, model.upper_limits_rad, point)
    p, R, J = model.pose_and_jacobian(point)
    est_out = np.empty(layout.estimate_size(n)) if estimate_out is None else estimate_out
    out = np.empty(layout.output_size(n)) if out is None else out
    dls_cycle(
        q,
        np.asarray(p, dtype=float),
        np.asarray(R, dtype=float),
        np.asarray(J, dtype=float),
        np.asarray(p_d_m, dtype=float),
        np.asarray(R_d, dtype=float),
        np.asarray(v_d, dtype=float),
        np.asarray(estimate, dtype=float),
        settings,
        model.lower_limits_rad,
        model.upper_limits_rad,
        model.speed_limits_rad_s,
        float(period_s),
        est_out,
        out,
        np.empty(layout.work_shape(n)) if work is None else work,
    )
    return IKCycle(out, est_out, n, period_s)
