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

With ``w_min = 1`` step 3 is the plain DLS (``W = I``).  If the damped normal
matrix is not numerically positive definite (lambda = 0 exactly at a
singularity) the cycle is repeated with the fallback damping
``max(lambda_max, FALLBACK_DAMPING)`` and ``damping_fallback`` is raised.
The :class:`~irb_drake.systems.dls_ik.DampedLeastSquaresIK` LeafSystem and the
batch engine both call :func:`ik_cycle`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .dls import damping_squared, dls_solve
from .estimator import SingularValueEstimate, estimate_from_svd, update_estimate
from .feedback import feedback_shaping, pose_error
from .kinematics import kinematics
from .parameters import CycleSettings
from .robot import CONTROL_PERIOD_S, IRB2000, RobotTable
from .saturation import saturate_increments
from .weighting import apply_weighting, wrist_normal, wrist_weight

#: Damping [Jacobian units] used when the damped normal matrix cannot be factored.
FALLBACK_DAMPING = 1e-3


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
    damping_fallback: np.ndarray  # () bool: the normal matrix needed the fallback damping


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
    q = np.asarray(q_rad, dtype=float)
    kin = kinematics(q, robot)
    eps = settings.epsilon
    sigma_hat = estimate.sigma6

    w = wrist_weight(sigma_hat, eps, settings.w_min)
    n = wrist_normal(kin.z4, kin.z5)
    Jt = apply_weighting(n, w, kin.J)
    exact = np.asarray(settings.exact_svd, dtype=bool)
    if exact.any():  # baseline: the laws use the exact sigma6 of this cycle's W J
        sigma_hat = np.where(exact, np.linalg.svd(Jt, compute_uv=False)[..., -1], sigma_hat)
    lambda2 = np.where(
        settings.constant_damping, np.square(settings.lambda_max), damping_squared(sigma_hat, eps, settings.lambda_max)
    )
    rho = np.where(settings.gain_shaping, feedback_shaping(sigma_hat, eps), 1.0)
    e = pose_error(kin.p_m, kin.R, p_d_m, R_d)
    v = np.asarray(v_d, dtype=float) + (rho * settings.feedback_gain)[..., None] * e
    vt = apply_weighting(n, w, v)

    qdot, G, ok = dls_solve(Jt, vt, lambda2)
    fallback = ~ok
    if np.any(fallback):
        lambda2 = np.where(ok, lambda2, np.maximum(settings.lambda_max, FALLBACK_DAMPING) ** 2)
        qdot, G, _ = dls_solve(Jt, vt, lambda2)

    new_estimate, crossed = update_estimate(G, estimate, lambda2, settings.track_sigma5)
    if exact.any():
        svd = estimate_from_svd(Jt)
        new_estimate = SingularValueEstimate(
            sigma5=np.where(exact, svd.sigma5, new_estimate.sigma5),
            sigma6=np.where(exact, svd.sigma6, new_estimate.sigma6),
            v5=np.where(exact[..., None], svd.v5, new_estimate.v5),
            v6=np.where(exact[..., None], svd.v6, new_estimate.v6),
        )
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
    )
