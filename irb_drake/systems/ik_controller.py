"""IKController: any inverse-kinematics scheme (:mod:`irb_drake.loop.ik_step`) as a LeafSystem."""

from __future__ import annotations

from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from irb_drake.control.cycle import IKCycle
from irb_drake.loop.ik_step import IKStep, cycle_of, telemetry_size
from irb_drake.systems._cycle_ports import declare_cycle_ports, declare_weight_port


class IKController(LeafSystem):
    """A scheme's step, once per control period, with the ports of the paper's controller.

    .. code-block:: text

        joint_positions     (n) [rad] ─────>┌──────────┐──> joint_increments       (n) [rad]
        desired_position    (3) [m] ───────>│          │──> joint_velocity_command (n) [rad/s]
        desired_orientation (9) row-major ─>│  scheme  │──> ... the scheme's ports (scheme.ports)
        desired_velocity    (6) [m/s;rad/s]>└──────────┘──> telemetry              the result, then the state

    Difference equations, at ``t_k = k T``: the outputs are the step at the inputs and the state ``x[k]``
    (direct feedthrough of the measured joint positions, so the increment computed from ``q[k]`` is applied by
    the servo's update at the same sample), and ``x[k+1]`` is the step's next state.  The state (discrete, the
    system's only group, ``scheme.state_size`` values) starts from ``scheme.start(q(0))`` in an initialization
    event.  The step is computed once per period, by the ``telemetry`` port (Drake caches output ports); the
    other ports and the update read it there, which costs fewer calls from Drake into Python than a cache entry.
    """

    def __init__(self, scheme: IKStep):
        super().__init__()
        self.set_name(scheme.name)
        self.scheme = scheme
        n = scheme.num_joints
        self._q = self.DeclareVectorInputPort("joint_positions", n)
        self._p_d = self.DeclareVectorInputPort("desired_position", 3)
        self._R_d = self.DeclareVectorInputPort("desired_orientation", 9)
        self._v_d = self.DeclareVectorInputPort("desired_velocity", 6)
        inputs = {self._q.ticket(), self._p_d.ticket(), self._R_d.ticket(), self._v_d.ticket()}
        self._state = None
        if scheme.state_size:
            self._state = self.DeclareDiscreteState(scheme.state_size)
            inputs.add(self.xd_ticket())
        for name in scheme.ports:
            if name == "wrist_weight":
                declare_weight_port(
                    self, lambda context: context.get_discrete_state(self._state).get_value(), scheme.wrist_weight
                )
            else:
                declare_cycle_ports(self, (name,), n, scheme.period_s, lambda c: self._telemetry.Eval(c), inputs)
        self._telemetry = self.DeclareVectorOutputPort(
            "telemetry", telemetry_size(scheme), self._calc_telemetry, prerequisites_of_calc=inputs
        )
        self._result_size = telemetry_size(scheme) - scheme.state_size
        if scheme.state_size:
            self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
            self.DeclarePeriodicDiscreteUpdateEvent(period_sec=scheme.period_s, offset_sec=0.0, update=self._update)

    def _calc_telemetry(self, context: Context, output: BasicVector):
        state = context.get_discrete_state_vector().CopyToVector() if self._state is not None else output.value()[:0]
        self.scheme.step(  # into the port's own vector, from fresh writable copies of the inputs and the state
            self._q.Eval(context),
            self._p_d.Eval(context),
            self._R_d.Eval(context).reshape(3, 3),
            self._v_d.Eval(context),
            state,
            output.get_mutable_value(),
        )

    def cycle(self, context: Context) -> IKCycle:
        """Everything the current step computed (a view of the cached ``telemetry``)."""
        return cycle_of(self.scheme, self._telemetry.Eval(context))

    def _initialize(self, context: Context, discrete_state: DiscreteValues):
        discrete_state.set_value(self._state, self.scheme.start(self._q.Eval(context)))

    def _update(self, context: Context, discrete_state: DiscreteValues):
        discrete_state.set_value(self._state, self._telemetry.Eval(context)[self._result_size :])
