"""JointIncrementServo: the plant, joint servos driven by joint increments."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from irb_drake.control.servo import initial_servo_state, servo_step
from irb_drake.io.servo_spec import IDEAL_SERVO, ServoSpec
from irb_drake.io.validation import check_joint_positions
from irb_drake.loop import telemetry
from irb_drake.loop.compilation import ensure_compiled
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.systems._cache import declare_cached


class SaturatedIncrements(NamedTuple):
    telemetry: np.ndarray  # (4 n,) [q, dq applied (within both limits) [rad], speed_saturated, range_clamped]
    servo_state: np.ndarray  # the servo's state (a lag's setpoint, a delay's queue) for the next period


class JointIncrementServo(LeafSystem):
    """Joint servos at the increment interface (paper Section V-A): ideal unless ``servo`` says otherwise.

    .. code-block:: text

                                      ┌──> joint_positions   (6) q[k] [rad]
        joint_increments ──> servo ───┼──> joint_velocities  (6) applied dq[k]/T [rad/s]
        (6) [rad]                     ├──> speed_saturated   (6) 1 where at the speed limit
                                      ├──> range_clamped     (6) 1 where stopped by the range
                                      └──> telemetry      (4 n) the four above, one vector

    Difference equation of the ideal servo, every period T from t = 0:
    ``q[k+1] = clamp(q[k] + clip(dq[k], -qdot_max T, qdot_max T), q_min, q_max)``
    (:func:`irb_drake.control.saturation.saturate_increments`); a first-order lag or a
    transport delay (:class:`~irb_drake.io.servo_spec.ServoSpec`) changes the increment
    applied, never the limits (:func:`irb_drake.control.servo.servo_step`).
    ``joint_positions`` is the state (with a lag's setpoint or a delay's queue
    beside it); the other outputs show what the update at the current sample applies.
    ``telemetry`` is ``[q, dq applied, speed_saturated, range_clamped]`` (:mod:`irb_drake.loop.telemetry`),
    for one logger.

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
        ensure_compiled()
        self.set_name("joint_servo")
        self._period_s = float(period_s)
        self._model = model
        self._n = n = model.num_joints
        self._increments = self.DeclareVectorInputPort("joint_increments", n)
        q0 = check_joint_positions("q0", np.asarray(q0_rad, dtype=float).tolist(), model)
        self._state = self.DeclareDiscreteState(q0)
        self.DeclareStateOutputPort("joint_positions", self._state)
        self._servo_settings = servo.settings()
        servo_state = np.empty(servo.state_size(n))
        initial_servo_state(np.array(q0, dtype=float), self._servo_settings, servo_state)
        self._servo_state = self.DeclareDiscreteState(servo_state)
        self._applied = declare_cached(
            self, "saturated increments", self._saturate, {self.xd_ticket(), self._increments.ticket()}
        )
        deps = {self._applied.ticket()}
        self.DeclareVectorOutputPort("joint_velocities", n, self._calc_velocities, prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("speed_saturated", n, self._calc_speed_sat, prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("range_clamped", n, self._calc_range, prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort(
            "telemetry", telemetry.servo_size(n), self._calc_telemetry, prerequisites_of_calc=deps
        )
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._period_s, offset_sec=0.0, update=self._update)

    def _positions(self, context: Context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def _saturate(self, context: Context) -> SaturatedIncrements:
        q = np.array(self._positions(context))  # a writable copy: Numba types read-only arrays apart
        m = self._model
        n = m.num_joints
        next_state = np.array(context.get_discrete_state(self._servo_state).get_value())  # advanced in place
        dq, saturated, clamped = np.empty(n), np.empty(n, bool), np.empty(n, bool)
        servo_step(
            q,
            self._increments.Eval(context),  # a fresh writable array of its own
            self._servo_settings,
            next_state,
            self._period_s,
            m.lower_limits_rad,
            m.upper_limits_rad,
            m.speed_limits_rad_s,
            dq,
            saturated,
            clamped,
        )
        return SaturatedIncrements(np.concatenate((q, dq, saturated, clamped)), next_state)

    def _update(self, context: Context, discrete_state: DiscreteValues):
        applied = self._applied.Eval(context)
        n = self._n
        discrete_state.set_value(self._state, applied.telemetry[:n] + applied.telemetry[n : 2 * n])
        discrete_state.set_value(self._servo_state, applied.servo_state)

    def _calc_velocities(self, context: Context, output: BasicVector):
        n = self._n
        output.SetFromVector(self._applied.Eval(context).telemetry[n : 2 * n] / self._period_s)

    def _calc_speed_sat(self, context: Context, output: BasicVector):
        n = self._n
        output.SetFromVector(self._applied.Eval(context).telemetry[2 * n : 3 * n])

    def _calc_range(self, context: Context, output: BasicVector):
        n = self._n
        output.SetFromVector(self._applied.Eval(context).telemetry[3 * n :])

    def _calc_telemetry(self, context: Context, output: BasicVector):
        output.SetFromVector(self._applied.Eval(context).telemetry)
