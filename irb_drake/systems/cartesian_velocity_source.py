"""CartesianVelocitySource: end-effector velocity commands (joystick, sliders) as a desired motion."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.motion.twist_integration import clamp_twist, integrate_pose, limit_lead

#: How far the desired pose may run ahead of the measured one: the leash [m], [rad].
MAX_LEAD_M = 0.02
MAX_LEAD_RAD = 0.05


class CartesianVelocitySource(LeafSystem):
    """Integrates a commanded twist into the desired pose the DLS controller tracks.

    .. code-block:: text

        velocity_command (6) [m/s; rad/s] ──>┌───────────────────┐──> desired_position    (3) [m]
        joint_positions  (n) [rad] ─────────>│ velocity_command_ │──> desired_orientation (9) row-major
                                             │ source            │──> desired_velocity    (6) [m/s; rad/s]
                                             └───────────────────┘──> leash_active        (1)

    State: the desired pose ``(p_d, R_d)``, set at initialization to the pose
    of the measured ``joint_positions``.  Every period T:
    ``v[k] = clamp(velocity_command)``, ``(p_d, R_d)[k+1] = integrate((p_d, R_d)[k], v[k], T)``
    then pulled back to within ``max_lead_m`` / ``max_lead_rad`` of the
    measured pose (:mod:`irb_drake.motion.twist_integration`).  ``desired_velocity``
    is ``v[k]``, so the same :class:`DampedLeastSquaresIK` serves trajectories
    and joystick input unchanged.
    """

    def __init__(
        self,
        *,
        max_linear_m_s: float = 0.5,
        max_angular_rad_s: float = 1.5,
        max_lead_m: float = MAX_LEAD_M,
        max_lead_rad: float = MAX_LEAD_RAD,
        period_s: float = CONTROL_PERIOD_S,
        model: KinematicModel = IRB2000_KINEMATICS,
    ):
        super().__init__()
        self.set_name("velocity_command_source")
        self._limits = (float(max_linear_m_s), float(max_angular_rad_s))
        self._lead = (float(max_lead_m), float(max_lead_rad))
        self._period_s = float(period_s)
        self._model = model
        self._command = self.DeclareVectorInputPort("velocity_command", 6)
        self._q = self.DeclareVectorInputPort("joint_positions", model.num_joints)
        self._p_d = self.DeclareDiscreteState(3)  # desired position [m]
        self._R_d = self.DeclareDiscreteState(9)  # desired orientation, row-major
        self._leash = self.DeclareDiscreteState(1)
        state = {self.xd_ticket()}
        self.DeclareVectorOutputPort("desired_position", 3, self._calc_position, prerequisites_of_calc=state)
        self.DeclareVectorOutputPort("desired_orientation", 9, self._calc_orientation, prerequisites_of_calc=state)
        self.DeclareVectorOutputPort(
            "desired_velocity", 6, self._calc_velocity, prerequisites_of_calc={self._command.ticket()}
        )
        self.DeclareStateOutputPort("leash_active", self._leash)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._period_s, offset_sec=0.0, update=self._update)

    def _twist(self, context: Context) -> np.ndarray:
        return clamp_twist(self._command.Eval(context), *self._limits)

    def _measured_pose(self, context: Context):
        p, R, _ = self._model.pose_and_jacobian(self._q.Eval(context))
        return p, R

    def _initialize(self, context: Context, discrete_state: DiscreteValues):
        p, R = self._measured_pose(context)
        discrete_state.set_value(self._p_d, p)
        discrete_state.set_value(self._R_d, R.reshape(9))
        discrete_state.set_value(self._leash, [0.0])

    def _update(self, context: Context, discrete_state: DiscreteValues):
        p_d = context.get_discrete_state(self._p_d).get_value()
        R_d = context.get_discrete_state(self._R_d).get_value().reshape(3, 3)
        p_d, R_d = integrate_pose(p_d, R_d, self._twist(context), self._period_s)
        p_d, R_d, pulled = limit_lead(p_d, R_d, *self._measured_pose(context), *self._lead)
        discrete_state.set_value(self._p_d, p_d)
        discrete_state.set_value(self._R_d, R_d.reshape(9))
        discrete_state.set_value(self._leash, [float(pulled)])

    def _calc_position(self, context: Context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._p_d).get_value())

    def _calc_orientation(self, context: Context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._R_d).get_value())

    def _calc_velocity(self, context: Context, output: BasicVector):
        output.SetFromVector(self._twist(context))
