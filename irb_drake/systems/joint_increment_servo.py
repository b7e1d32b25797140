"""JointIncrementServo: the plant, joint servos driven by joint increments."""

from __future__ import annotations

import functools

import numpy as np
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from irb_drake.control.servo import BoundServo, initial_servo_state
from irb_drake.io.servo_spec import IDEAL_SERVO, ServoSpec
from irb_drake.io.validation import check_joint_positions
from irb_drake.loop import telemetry
from irb_drake.model.joint_limits import joint_limits
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel
from irb_drake.model.robot import CONTROL_PERIOD_S


class JointIncrementServo(LeafSystem):
    """Joint servos at the increment interface (paper Section V-A): ideal unless ``servo`` says otherwise.

    .. code-block:: text

                                      ┌──> joint_positions   (6) q[k] [rad]
        joint_increments ──> servo ───┼──> joint_velocities  (6) applied dq[k]/T [rad/s]
        (6) [rad]                     ├──> speed_saturated   (6) 1 where at the speed limit
                                      ├──> range_clamped     (6) 1 where stopped by the range
                                      └──> telemetry  (4 n + s) the four above, one vector,
                                                              then the servo model's state

    Difference equation of the ideal servo, every period T from t = 0:
    ``q[k+1] = clamp(q[k] + clip(dq[k], -qdot_max T, qdot_max T), q_min, q_max)``
    (:func:`irb_drake.control.saturation.saturate_increments`); a first-order lag or a
    transport delay (:class:`~irb_drake.io.servo_spec.ServoSpec`) changes the increment
    applied, never the limits (:func:`irb_drake.control.servo.servo_step`).
    ``joint_positions`` is the state (with a lag's setpoint or a delay's queue
    beside it); the other outputs show what the update at the current sample applies.
    ``telemetry`` is ``[q, dq applied, speed_saturated, range_clamped]`` followed by the servo
    model's state for the next period (:mod:`irb_drake.loop.telemetry`), for one logger: the step
    is computed there, once per period, and the other ports and the update read it.

    ``q0_rad`` must hold one finite angle per joint, inside the joint ranges
    (:class:`~irb_drake.errors.InputError`, a ``ValueError``, otherwise).
    """

    def __init__(
        self,
        q0_rad: np.ndarray,
        *,
        period_s: float = CONTROL_PERIOD_S,
        model: KinematicModel = IRB2000_KINEMATICS,
        servo: ServoSpec = IDEAL_SERVO,
    ):
        super().__init__()
        self.set_name("joint_servo")
        self._period_s = float(period_s)
        self._model = model
        self._n = n = model.num_joints
        self._increments = self.DeclareVectorInputPort("joint_increments", n)
        q0 = check_joint_positions("q0", np.asarray(q0_rad, dtype=float).tolist(), model)
        self._state = self.DeclareDiscreteState(q0)
        self._positions = self.DeclareStateOutputPort("joint_positions", self._state)
        self._servo_settings = servo.settings()
        servo_state = np.empty(servo.state_size(n))
        initial_servo_state(np.array(q0, dtype=float), self._servo_settings, servo_state)
        self._servo_state = self.DeclareDiscreteState(servo_state)
        self._has_servo_state = servo_state.size > 0  # the ideal servo has no state of its own
        inputs = {self.xd_ticket(), self._increments.ticket()}
        self._slices = at = telemetry.servo_slices(n)
        self._at_q, self._at_applied, self._at_flags, self._at_state = at["q"], at["applied"], at["flags"], at["state"]
        self._flags = np.zeros((2, n), np.uint8)  # the step's two flags, written, then copied into the telemetry
        self._servo = BoundServo(self._servo_settings, self._period_s, joint_limits(model))
        for name, part in (("joint_velocities", "applied"), ("speed_saturated",) * 2, ("range_clamped",) * 2):
            self.DeclareVectorOutputPort(
                name, n, functools.partial(self._calc_part, part), prerequisites_of_calc=inputs
            )
        # The step is computed here; the ports above and the update read it. Declared last, so those keep
        # their indices.
        self._telemetry = self.DeclareVectorOutputPort(
            "telemetry", telemetry.servo_size(n, servo_state.size), self._calc_telemetry, prerequisites_of_calc=inputs
        )
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._period_s, offset_sec=0.0, update=self._update)

    def _calc_telemetry(self, context: Context, output: BasicVector):
        values = output.get_mutable_value()  # the step writes into the port's own vector
        q = self._positions.Eval(context)
        next_state = values[self._at_state]
        if self._has_servo_state:
            next_state[:] = context.get_discrete_state(self._servo_state).get_value()  # advanced in place
        flags = self._flags
        self._servo.step(q, self._increments.Eval(context), next_state, values[self._at_applied], flags[0], flags[1])
        values[self._at_q] = q
        values[self._at_flags] = flags.reshape(-1)

    def _calc_part(self, part: str, context: Context, output: BasicVector):
        """Part ``part`` of the telemetry (:func:`~irb_drake.loop.telemetry.servo_slices`); the increment
        applied as a velocity [rad/s]."""
        values = self._telemetry.Eval(context)[self._slices[part]]
        output.SetFromVector(values / self._period_s if part == "applied" else values)

    def _update(self, context: Context, discrete_state: DiscreteValues):
        values = self._telemetry.Eval(context)
        discrete_state.set_value(self._state, values[self._at_q] + values[self._at_applied])
        if self._has_servo_state:
            discrete_state.set_value(self._servo_state, values[self._at_state])
