"""DampedLeastSquaresIK: the paper's inverse-kinematics controller as a LeafSystem."""

from __future__ import annotations

from pydrake.systems.framework import Context

from irb_drake.control.estimator import SingularValueEstimate
from irb_drake.io.parameters import IKParameters
from irb_drake.loop.ik_step import DampedLeastSquares
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.systems.ik_controller import IKController


class DampedLeastSquaresIK(IKController):
    """Damped least-squares inverse kinematics with on-line singular-value estimates.

    .. code-block:: text

        joint_positions     (n) [rad] ─────>┌──────────┐──> joint_increments         (n) [rad]
        desired_position    (3) [m] ───────>│          │──> joint_velocity_command   (n) [rad/s]
        desired_orientation (9) row-major ─>│  dls_ik  │──> damping                  (1) lambda
        desired_velocity    (6) [m/s;rad/s]>└──────────┘──> wrist_weight             (1) w
                                                         ──> feedback_shaping         (1) rho
                                                         ──> singular_value_estimates (2) sigma5, sigma6
                                                         ──> translation_error        (3) e_t [m]
                                                         ──> orientation_error        (3) e_o [rad]
                                                         ──> estimate_crossing        (1) 1 on a swap
                                                         ──> damping_fallback         (1) 1 if used
                                                         ──> fault                    (1) input fault mask
                                                         ──> weighting_direction      (6) d of W
                                                         ──> telemetry                all of the above, one vector

    For an arm of n joints (n >= 6).  State (discrete, 2 + 2m): the estimate
    ``[sigma5_hat, sigma6_hat, v5_hat, v6_hat]`` of the two smallest singular
    values of the weighted Jacobian ``W J`` and their singular vectors: input
    vectors (m = n = 6, the joint-space form) or output vectors (m = 6 < n, the
    task-space form of a redundant arm; :func:`irb_drake.control.layout.solve_size`).
    An initialization event sets it from a full
    SVD at the measured ``q(0)``; afterwards it changes only by the one
    inverse-iteration step per period of :func:`irb_drake.control.cycle.dls_cycle`.

    Difference equations, at ``t_k = k T``: the outputs are
    ``dls_cycle(q[k], p_d(t_k), R_d, v_d(t_k), est[k])`` (direct feedthrough of
    the measured joint positions, so the increment computed from ``q[k]`` is
    applied by the servo's update at the same sample), and ``est[k+1]`` is the
    cycle's updated estimate.  ``singular_value_estimates`` reports that
    updated estimate, which belongs to ``W J(q[k])``; the weight ``w`` is a
    function of the state (eq. 24) and does not depend on the inputs.
    ``telemetry`` is the cycle's result vector followed by the whole updated
    estimate (:class:`~irb_drake.systems.ik_controller.IKController`): the cycle is computed there,
    once per period, and the other ports and the update read it.
    """

    def __init__(
        self,
        params: IKParameters,
        *,
        period_s: float = CONTROL_PERIOD_S,
        model: KinematicModel = IRB2000_KINEMATICS,
    ):
        self.params = params
        super().__init__(DampedLeastSquares(params.cycle_settings(model.wrist_joints), model, period_s))

    def estimate(self, context: Context) -> SingularValueEstimate:
        """The singular-value estimate held in this system's state."""
        return SingularValueEstimate.from_vector(context.get_discrete_state_vector().get_value())
