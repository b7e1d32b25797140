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

import math

import numpy as np
from numba import njit

from irb_drake.control import layout as L
from irb_drake.control.damping import damping_squared
from irb_drake.control.estimator import estimate_from_svd, estimate_step
from irb_drake.control.faults import input_fault, kinematics_point
from irb_drake.control.feedback import feedback_shaping, pose_error
from irb_drake.control.linalg import cholesky_upper, copy_into, damped_solution, damped_system, kernel_array
from irb_drake.control.saturation import saturate_increments
from irb_drake.control.weighting import weight_along, weighting_direction, wrist_weight

#: Smallest damping [Jacobian units] of a repeated cycle (the fallback).
FALLBACK_DAMPING = 1e-3
#: A DLS joint velocity above this multiple of a joint's speed limit makes the cycle check its damping.
RETRY_SPEED_RATIO = 10.0


@njit(cache=True)
def initial_estimate(J, settings, est_out):
    """The estimate at t = 0: a full SVD of the weighted Jacobian ``W J`` (6, n) into ``est_out``.

    The weight depends on sigma6 of the weighted Jacobian itself; it is taken from the
    unweighted sigma6 (exact for the DLS scheme, and for WDLS whenever the start lies
    outside the singular region).  The singular direction is that of the same SVD.
    """
    U, sigma, _ = np.linalg.svd(J)
    w = wrist_weight(sigma[5], settings[L.EPSILON], settings[L.W_MIN])
    d = np.empty(6)
    if int(settings[L.WEIGHTING]) == L.SINGULAR_DIRECTION_WEIGHTING:
        copy_into(d, U[:, 5])
    else:
        weighting_direction(J, est_out, settings, d)  # the wrist normal, or none: reads no estimate
    Jt = J.copy()
    weight_along(d, w, Jt)
    estimate_from_svd(Jt, est_out)


@njit(cache=True)
def dls_cycle(q, p, R, J, p_d, R_d, v_d, est, settings, lower, upper, speed, period_s, est_out, out):
    """One cycle: joint increments and diagnostics into ``out``, the next estimate into ``est_out``.

    Shapes for an arm of ``n`` joints: ``q`` (n,); ``p`` (3,), ``R`` (3, 3), ``J`` (6, n) at ``q``;
    ``p_d`` (3,), ``R_d`` (3, 3), ``v_d`` (6,); ``est``, ``est_out`` (``layout.estimate_size(n)``,); ``settings``
    (``layout.SETTINGS_SIZE``,); limits (n,) [rad, rad/s]; ``out`` (``layout.output_size(n)``,).
    """
    n = q.shape[0]
    m = est.shape[0] // 2 - 1  # the damped system's size (layout.solve_size)
    eps, lam_max = settings[L.EPSILON], settings[L.LAMBDA_MAX]
    gain = settings[L.FEEDBACK_GAIN]
    track5 = settings[L.TRACK_SIGMA5] > 0.5
    shaping = settings[L.GAIN_SHAPING] > 0.5
    constant = settings[L.CONSTANT_DAMPING] > 0.5
    exact = settings[L.EXACT_SVD] > 0.5
    dq = out[0:n]
    qdot = out[n : 2 * n]
    limited = out[2 * n : 3 * n]
    e = out[3 * n : 3 * n + 6]
    scalars = 3 * n + 6
    d = out[scalars + L.SCALARS : scalars + L.SCALARS + 6]

    # eq. 24 at the estimate held in the state
    sigma_hat = est[L.SIGMA6]
    w = wrist_weight(sigma_hat, eps, settings[L.W_MIN])
    out[scalars + L.WRIST_WEIGHT] = w

    fault = input_fault(q, p_d, R_d, v_d, lower, upper)
    out[scalars + L.FAULT] = fault
    if fault != 0:  # hold still, hold the estimate, zero errors
        dq[:] = 0.0
        qdot[:] = 0.0
        limited[:] = 0.0
        e[:] = 0.0
        d[:] = 0.0
        out[scalars + L.DAMPING] = math.sqrt(damping_squared(sigma_hat, eps, lam_max, constant))
        out[scalars + L.FEEDBACK_SHAPING] = feedback_shaping(sigma_hat, eps, shaping)
        out[scalars + L.CROSSED] = 0.0
        out[scalars + L.FALLBACK] = 0.0
        copy_into(est_out, est)
        return

    # the weighted task Jt = W J (eq. 23)
    weighting_direction(J, est, settings, d)
    Jt = J.copy()
    weight_along(d, w, Jt)
    exact_estimate = np.empty(2 + 2 * m)
    if exact:  # baseline: the laws use the exact sigma6 of this cycle's W J
        estimate_from_svd(Jt, exact_estimate)
        sigma_hat = exact_estimate[L.SIGMA6]

    # eqs. 10 and 27
    lambda2 = damping_squared(sigma_hat, eps, lam_max, constant)
    rho = feedback_shaping(sigma_hat, eps, shaping)
    out[scalars + L.FEEDBACK_SHAPING] = rho

    # vt = W (v_d + rho K e) (eqs. 25-26)
    pose_error(p, R, p_d, R_d, e)
    v = np.empty(6)
    for i in range(6):
        v[i] = v_d[i] + rho * gain * e[i]
    weight_along(d, w, v)

    # (Jt^T Jt + lambda^2 I) qdot = Jt^T vt by Cholesky, and one inverse-iteration step sharing G
    M = np.empty((m, m))
    y = np.empty(m)
    G = np.empty((m, m))
    damped_system(Jt, v, lambda2, M, y)
    ok = cholesky_upper(M, G)
    fresh = np.empty(2 + 2 * m)
    crossed = False
    too_fast = True
    if ok:
        damped_solution(G, y, Jt, qdot)
        crossed = estimate_step(G, est, lambda2, track5, fresh)
        too_fast = False
        for i in range(n):
            if not abs(qdot[i]) / speed[i] <= RETRY_SPEED_RATIO:
                too_fast = True

    # the fallback: repeat with more damping
    fallback = (not ok) or (too_fast and damping_squared(fresh[L.SIGMA6], eps, lam_max, constant) > lambda2)
    if fallback:
        floor = FALLBACK_DAMPING * FALLBACK_DAMPING
        if ok:
            lambda2 = max(damping_squared(fresh[L.SIGMA6], eps, lam_max, constant), floor)
        else:
            lambda2 = max(lam_max * lam_max, floor)
        damped_system(Jt, v, lambda2, M, y)
        if cholesky_upper(M, G):
            damped_solution(G, y, Jt, qdot)
        else:  # no solution: stand still; an identity factor keeps the estimate finite
            qdot[:] = 0.0
            G[:, :] = 0.0
            for i in range(m):
                G[i, i] = 1.0
        crossed_again = estimate_step(G, fresh if ok else est, lambda2, track5, est_out)
        crossed = (crossed != crossed_again) if ok else crossed_again
    else:
        copy_into(est_out, fresh)
    if exact:
        copy_into(est_out, exact_estimate)

    # the increment, within the speed limits and the joint range
    step = np.empty(n)
    for i in range(n):
        step[i] = qdot[i] * period_s
    speed_saturated = np.empty(n, dtype=np.bool_)
    range_clamped = np.empty(n, dtype=np.bool_)
    saturate_increments(q, step, period_s, lower, upper, speed, dq, speed_saturated, range_clamped)
    for i in range(n):
        limited[i] = 1.0 if (speed_saturated[i] or range_clamped[i]) else 0.0
    out[scalars + L.DAMPING] = math.sqrt(lambda2)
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
        return float(self.outputs[L.scalar_index(self._n, name)])

    @property
    def joint_increments_rad(self) -> np.ndarray:
        """(n,) increments to command [rad], within the limits."""
        return self.outputs[L.dq_slice(self._n)]

    @property
    def joint_velocity_rad_s(self) -> np.ndarray:
        """(n,) joint_increments / T [rad/s]."""
        return self.joint_increments_rad / self._period_s

    @property
    def dls_joint_velocity_rad_s(self) -> np.ndarray:
        """(n,) the DLS solution before limiting [rad/s]."""
        return self.outputs[L.qdot_slice(self._n)]

    @property
    def command_limited(self) -> np.ndarray:
        """(n,) bool: the limits changed this joint's increment."""
        return self.outputs[L.limited_slice(self._n)] > 0.5

    @property
    def pose_error(self) -> np.ndarray:
        """(6,) e = [e_t (m); e_o (rad)]."""
        return self.outputs[L.error_slice(self._n)]

    @property
    def damping(self) -> float:
        """lambda actually used."""
        return self._scalar(L.DAMPING)

    @property
    def wrist_weight(self) -> float:
        """w of eq. 24."""
        return self._scalar(L.WRIST_WEIGHT)

    @property
    def feedback_shaping(self) -> float:
        """rho of eq. 27."""
        return self._scalar(L.FEEDBACK_SHAPING)

    @property
    def crossed(self) -> bool:
        """sigma5/sigma6 estimates swapped this cycle."""
        return self._scalar(L.CROSSED) > 0.5

    @property
    def damping_fallback(self) -> bool:
        """The cycle was repeated with more damping."""
        return self._scalar(L.FALLBACK) > 0.5

    @property
    def fault(self) -> int:
        """Input fault bit mask (irb_drake.control.faults), 0 when the inputs are fine."""
        return int(self._scalar(L.FAULT))

    @property
    def weighting_direction(self) -> np.ndarray:
        """(6,) unit d of W = I - (1 - w) d d^T, zero without weighting."""
        return self.outputs[L.direction_slice(self._n)]


def start_estimate(q_rad: np.ndarray, settings: np.ndarray, model) -> np.ndarray:
    """The estimate at t = 0 (:func:`initial_estimate`) at the measured ``q`` of a kinematic ``model``.

    Joint angles that the fault gate refuses are replaced by its stand-in first, so the start never
    fails; the first cycle then reports the fault and holds this estimate while it lasts.
    """
    q = np.array(q_rad, dtype=float)
    _, _, J = model.pose_and_jacobian(kinematics_point(q, model.lower_limits_rad, model.upper_limits_rad))
    est = np.empty(L.estimate_size(model.num_joints))
    initial_estimate(np.ascontiguousarray(J), settings, est)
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
        (new arrays when not given).
    """
    out, estimate_out = ik_cycle_vectors(
        q_rad, p_d_m, R_d, v_d, estimate, settings, model, period_s, out=out, estimate_out=estimate_out
    )
    return IKCycle(out, estimate_out, model.num_joints, period_s)


def ik_cycle_vectors(
    q_rad, p_d_m, R_d, v_d, estimate, settings, model, period_s, *, out=None, estimate_out=None
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`ik_cycle` as :func:`dls_cycle`'s flat vectors ``(out, est_out)`` (:mod:`irb_drake.control.layout`)."""
    n = model.num_joints
    q = kernel_array(q_rad)  # Drake's state values are read-only arrays, a type of their own to Numba
    p, R, J = model.pose_and_jacobian(kinematics_point(q, model.lower_limits_rad, model.upper_limits_rad))
    est_out = np.empty(L.estimate_size(n)) if estimate_out is None else estimate_out
    out = np.empty(L.output_size(n)) if out is None else out
    dls_cycle(
        q,
        p,
        R,
        kernel_array(J),
        kernel_array(p_d_m),
        kernel_array(R_d),
        kernel_array(v_d),
        kernel_array(estimate),
        settings,
        model.lower_limits_rad,
        model.upper_limits_rad,
        model.speed_limits_rad_s,
        float(period_s),
        est_out,
        out,
    )
    return out, est_out
