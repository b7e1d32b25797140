"""DampedLeastSquaresIK: the paper's inverse-kinematics controller as a LeafSystem."""

from __future__ import annotations

from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from irb_drake.control import layout
from irb_drake.control.cycle import IKCycle, start_estimate
from irb_drake.control.estimator import SingularValueEstimate
from irb_drake.io.parameters import IKParameters
from irb_drake.loop import telemetry
from irb_drake.loop.closed_loop import telemetry_cycle
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.systems._cycle_ports import declare_cycle_ports, declare_weight_port


class DampedLeastSquaresIK(LeafSystem):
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
    ``telemetry`` is the cycle's output vector followed by the whole updated
    estimate (:mod:`irb_drake.loop.telemetry`): the cycle is computed there,
    once per period, and the other ports and the update read it.
    """

    def __init__(
        self,
        params: IKParameters,
        *,
        period_s: float = CONTROL_PERIOD_S,
        model: KinematicModel = IRB2000_KINEMATICS,
    ):
        super().__init__()
        self.set_name("dls_ik")
        self.params = params
        self._model = model
        self._settings = params.cycle_settings(model.wrist_joints)
        self._period_s = float(period_s)
        # the closed form runs kinematics and law in one compiled call; any other model through its Python methods
        self._cycle_into = telemetry_cycle(self._settings, model, self._period_s)

        self._q = self.DeclareVectorInputPort("joint_positions", model.num_joints)
        self._p_d = self.DeclareVectorInputPort("desired_position", 3)
        self._R_d = self.DeclareVectorInputPort("desired_orientation", 9)
        self._v_d = self.DeclareVectorInputPort("desired_velocity", 6)
        self._state = self.DeclareDiscreteState(layout.estimate_size(model.num_joints))  # the only group

        n = model.num_joints
        inputs = {self.xd_ticket(), self._q.ticket(), self._p_d.ticket(), self._R_d.ticket(), self._v_d.ticket()}
        declare_cycle_ports(self, ("joint_increments", "joint_velocity_command", "damping"), n, self.cycle, inputs)
        declare_weight_port(self, self._state, self._settings)
        later = ("feedback_shaping", "singular_value_estimates", "translation_error", "orientation_error",
                 "estimate_crossing", "damping_fallback", "fault", "weighting_direction")  # fmt: skip
        declare_cycle_ports(self, later, n, self.cycle, inputs)
        # The cycle is computed once per period, by the telemetry port (Drake caches output ports); the other
        # ports and the update read it there, which costs fewer calls from Drake into Python than a cache entry.
        self._telemetry = self.DeclareVectorOutputPort(
            "telemetry", telemetry.controller_size(n), self._calc_telemetry, prerequisites_of_calc=inputs
        )
        self._outputs = layout.output_size(n)

        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._period_s, offset_sec=0.0, update=self._update)

    def estimate(self, context: Context) -> SingularValueEstimate:
        """The singular-value estimate held in this system's state."""
        return SingularValueEstimate.from_vector(context.get_discrete_state(self._state).get_value())

    def _calc_telemetry(self, context: Context, output: BasicVector):
        self._cycle_into(  # into the port's own vector, from fresh writable copies of the inputs and the state
            self._q.Eval(context),
            self._p_d.Eval(context),
            self._R_d.Eval(context).reshape(3, 3),
            self._v_d.Eval(context),
            context.get_discrete_state_vector().CopyToVector(),  # the estimate: this system's one state group
            output.get_mutable_value(),
        )

    def cycle(self, context: Context) -> IKCycle:
        """Everything the current cycle computed (a view of the cached ``telemetry``)."""
        values = self._telemetry.Eval(context)
        n = self._model.num_joints
        return IKCycle(values[: self._outputs], values[self._outputs :], n, self._period_s)

    def _initialize(self, context: Context, discrete_state: DiscreteValues):
        discrete_state.set_value(self._state, start_estimate(self._q.Eval(context), self._settings, self._model))

    def _update(self, context: Context, discrete_state: DiscreteValues):
        discrete_state.set_value(self._state, self._telemetry.Eval(context)[self._outputs :])
