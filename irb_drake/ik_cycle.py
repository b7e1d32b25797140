"""One control cycle of the damped least-squares inverse kinematics.

The paper's real-time loop (Section V-A: input joint angles, calculate joint
increments, output joint increments) as one pure, vectorised function.  At a
measured configuration ``q`` with desired pose ``(p_d, R_d)``, desired velocity
``v_d`` and the previous singular-value estimate:

1. kinematics: ``p, R, J`` and the wrist axes ``z4, z5`` (closed form);
2. from ``sigma6_hat``: weight ``w`` (eq. 24), damping ``lambda^2`` (eq. 10),
   feedback shaping ``rho`` (eq. 27);
3. weighted task ``Jt = W J``, ``vt = W (v_d + rho K e)`` (eqs. 19, 23, 25, 26);
   (baselines: ``damping = "constant"`` uses lambda_max throughout, and
   ``estimator = "svd"`` takes sigma6 and the next estimate from a full SVD of ``Jt``);
4. ``(Jt^T Jt + lambda^2 I) qdot = Jt^T vt`` by Cholesky (eqs. 4, 20, 28-30);
5. one inverse-iteration step of the sigma6 (and sigma5) estimates reusing the
   Cholesky factor, with the swap on a crossing (eqs. 11-17, 31-33);
6. the increment ``T qdot``, limited to the joint speed limits and range.

With ``w_min = 1`` step 3 is the plain DLS (``W = I``).

Fallback (``damping_fallback``): the estimate can lag the truth, so that
sigma6_hat >= epsilon gives lambda = 0 while J is singular.  The cycle is then
repeated with more damping, when either (a) ``Jt^T Jt + lambda^2 I`` is not
numerically positive definite: lambda = max(lambda_max, FALLBACK_DAMPING); or
(b) the DLS joint velocity exceeds RETRY_SPEED_RATIO times a joint's speed
limit while this cycle's own inverse-iteration step already gives an estimate
that asks for more damping than was used: lambda from that fresher estimate
(at least FALLBACK_DAMPING), whose iteration then continues on the repeated
factorisation.  Neither happens on the paper's trajectories, whose DLS
velocities stay below the limits; with lambda_max = 0 (the plain inverse) only
(a) applies.

Faults (``fault``, :mod:`irb_drake.faults`): non-finite or absurd inputs give
zero increments, the estimate held, zero errors, and the fault bit mask.
The :class:`~irb_drake.systems.dls_ik.DampedLeastSquaresIK` LeafSystem and the
batch engine both call :func:`ik_cycle`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .dls import damping_squared, dls_solve
from .estimator import SingularValueEstimate, estimate_from_svd, update_estimate
from .faults import input_fault_code
from .feedback import feedback_shaping, pose_error
from .kinematics import kinematics
from .parameters import CycleSettings
from .robot import CONTROL_PERIOD_S, IRB2000, RobotTable
from .saturation import saturate_increments
from .weighting import apply_weighting, wrist_normal, wrist_weight

#: Smallest damping [Jacobian units] of a repeated cycle (the fallback).
FALLBACK_DAMPING = 1e-3
#: A DLS joint velocity above this multiple of a joint's speed limit makes the cycle check its damping.
RETRY_SPEED_RATIO = 10.0


class IKCycle(NamedTuple):
    """What one cycle computes (shapes for one run; a batch adds leading dims)."""

    joint_increments_rad: np.ndarray  # (6,) increments to command, within the limits
    joint_velocity_rad_s: np.ndarray  # (6,) joint_increments / T
    dls_joint_velocity_rad_s: np.ndarray  # (6,) DLS solution before limiting
    command_limited: np.ndarray  # (6,) bool: the limits changed this joint's increment
    damping: np.ndarray  # () lambda actually used
    wrist_weight: np.ndarray  # () w
    feedback_shaping: np.ndarray  # () rho
    pose_error: np.ndarray  # (6,) e = [e_t (m); e_o (rad)]
    estimate: SingularValueEstimate  # updated estimate, of the singular values of Jt(q)
    crossed: np.ndarray  # () bool: sigma5/sigma6 estimates swapped this cycle
    damping_fallback: np.ndarray  # () bool: the cycle was repeated with more damping
    fault: np.ndarray  # () int: input fault bit mask (irb_drake.faults), 0 when the inputs are fine


def weighted_jacobian(q: np.ndarray, w: np.ndarray, robot: RobotTable = IRB2000) -> np.ndarray:
    """``W(q, w) J(q)``, the matrix the controller inverts (eqs. 19, 23)."""
    kin = kinematics(q, robot)
    return apply_weighting(wrist_normal(kin.z4, kin.z5), w, kin.J)


def initial_estimate(q: np.ndarray, settings: CycleSettings, robot: RobotTable = IRB2000) -> SingularValueEstimate:
    """Start of the estimator at t = 0: full SVD of the weighted Jacobian at ``q``.

    The weight depends on sigma6 of the weighted Jacobian itself; it is taken
    from the unweighted sigma6 (exact for the DLS scheme, and for WDLS whenever
    the start lies outside the singular region).
    """
    # Joint angles that the fault gate refuses (non-finite, or out of range): start from the gate's stand-in.
    # The first cycle then reports the fault, commands zero increments and holds this estimate while it lasts.
    q = np.asarray(q, dtype=float)
    faulted = input_fault_code(q, np.zeros(3), np.eye(3), np.zeros(6), robot) != 0
    q = _safe_inputs(q, np.zeros(3), np.eye(3), np.zeros(6), faulted, robot)[0]
    J = weighted_jacobian(q, np.ones(np.shape(q)[:-1]), robot)
    sigma6 = np.linalg.svd(J, compute_uv=False)[..., -1]
    w = wrist_weight(sigma6, settings.epsilon, settings.w_min)
    return estimate_from_svd(weighted_jacobian(q, w, robot))


def ik_cycle(
    q_rad: np.ndarray,
    p_d_m: np.ndarray,
    R_d: np.ndarray,
    v_d: np.ndarray,
    estimate: SingularValueEstimate,
    settings: CycleSettings,
    *,
    period_s: float = CONTROL_PERIOD_S,
    robot: RobotTable = IRB2000,
) -> IKCycle:
    """Compute one cycle's joint increments and the updated estimates.

    Parameters
    ----------
    q_rad : (..., 6) measured joint angles [rad].
    p_d_m : (..., 3) desired position of frame 6 [m].
    R_d : (..., 3, 3) desired orientation of frame 6.
    v_d : (..., 6) desired spatial velocity [m/s; rad/s], base frame.
    estimate : the singular-value estimate from the previous cycle.
    settings : :class:`~irb_drake.parameters.CycleSettings`, fields broadcast.
    period_s : control period T [s].
    """
    fault = input_fault_code(q_rad, p_d_m, R_d, v_d, robot)
    faulted = fault != 0
    q, p_d_m, R_d, v_d = _safe_inputs(q_rad, p_d_m, R_d, v_d, faulted, robot)
    kin = kinematics(q, robot)
    eps = settings.epsilon
    sigma_hat = estimate.sigma6

    w = wrist_weight(sigma_hat, eps, settings.w_min)
    n = wrist_normal(kin.z4, kin.z5)
    Jt = apply_weighting(n, w, kin.J)
    exact = np.asarray(settings.exact_svd, dtype=bool)
    if exact.any():  # baseline: the laws use the exact sigma6 of this cycle's W J
        sigma_hat = np.where(exact, np.linalg.svd(Jt, compute_uv=False)[..., -1], sigma_hat)

    def damping_law(sigma):
        law = damping_squared(sigma, eps, settings.lambda_max)
        return np.where(settings.constant_damping, np.square(settings.lambda_max), law)

    lambda2 = damping_law(sigma_hat)
    rho = np.where(settings.gain_shaping, feedback_shaping(sigma_hat, eps), 1.0)
    e = pose_error(kin.p_m, kin.R, p_d_m, R_d)
    v = v_d + (rho * settings.feedback_gain)[..., None] * e
    vt = apply_weighting(n, w, v)

    qdot, G, ok = dls_solve(Jt, vt, lambda2)
    new_estimate, crossed = update_estimate(G, estimate, lambda2, settings.track_sigma5)

    # Fallback: repeat the cycle with more damping when the matrix could not be factored, or when
    # the solution is far beyond every speed limit although this cycle's own estimate asks for
    # more damping than was used (the estimate lagged a singularity; lambda = 0 with J singular).
    with np.errstate(invalid="ignore"):
        too_fast = ~(np.max(np.abs(qdot) / robot.speed_limits, axis=-1) <= RETRY_SPEED_RATIO)
    lambda2_fresh = damping_law(new_estimate.sigma6)
    retry = ~ok | (too_fast & (lambda2_fresh > lambda2))
    if retry.any():
        floor = FALLBACK_DAMPING**2
        lambda2_retry = np.where(
            ok, np.maximum(lambda2_fresh, floor), np.maximum(np.square(settings.lambda_max), floor)
        )
        lambda2 = np.where(retry, lambda2_retry, lambda2)
        qdot_retry, G, _ = dls_solve(Jt, vt, lambda2)
        start = _select(ok, new_estimate, estimate)  # a failed factor gives no usable first step
        estimate_retry, crossed_retry = update_estimate(G, start, lambda2, settings.track_sigma5)
        qdot = np.where(retry[..., None], qdot_retry, qdot)
        crossed = np.where(retry, np.where(ok, crossed ^ crossed_retry, crossed_retry), crossed)
        new_estimate = _select(retry, estimate_retry, new_estimate)
    fallback = retry

    if exact.any():
        new_estimate = _select(exact, estimate_from_svd(Jt), new_estimate)
    if faulted.any():  # hold still and hold the estimate
        lambda2 = np.where(faulted, damping_law(sigma_hat), lambda2)
        qdot = np.where(faulted[..., None], 0.0, qdot)
        e = np.where(faulted[..., None], 0.0, e)
        new_estimate = _select(faulted, estimate, new_estimate)
        crossed = crossed & ~faulted
        fallback = fallback & ~faulted
    limited = saturate_increments(q, qdot * period_s, period_s, robot)
    return IKCycle(
        joint_increments_rad=limited.dq_rad,
        joint_velocity_rad_s=limited.dq_rad / period_s,
        dls_joint_velocity_rad_s=qdot,
        command_limited=limited.speed_saturated | limited.range_clamped,
        damping=np.sqrt(lambda2),
        wrist_weight=w,
        feedback_shaping=rho,
        pose_error=e,
        estimate=new_estimate,
        crossed=crossed,
        damping_fallback=fallback,
        fault=fault,
    )


def _select(mask: np.ndarray, a: SingularValueEstimate, b: SingularValueEstimate) -> SingularValueEstimate:
    """``a`` where ``mask`` (per run) is True, else ``b``."""
    mask = np.asarray(mask, dtype=bool)
    return SingularValueEstimate(
        sigma5=np.where(mask, a.sigma5, b.sigma5),
        sigma6=np.where(mask, a.sigma6, b.sigma6),
        v5=np.where(mask[..., None], a.v5, b.v5),
        v6=np.where(mask[..., None], a.v6, b.v6),
    )


def _safe_inputs(q, p_d, R_d, v_d, faulted, robot):
    """The inputs as float arrays, with harmless stand-ins in faulted runs (their results are discarded)."""
    q, p_d, R_d, v_d = (np.asarray(x, dtype=float) for x in (q, p_d, R_d, v_d))
    if not np.any(faulted):
        return q, p_d, R_d, v_d
    f = np.asarray(faulted)[..., None]
    q = np.where(f, np.clip(np.nan_to_num(q), robot.lower_limits, robot.upper_limits), q)
    p_d = np.where(f, 0.0, p_d)
    R_d = np.where(f[..., None], np.eye(3), R_d)
    v_d = np.where(f, 0.0, v_d)
    return q, p_d, R_d, v_d
