"""VelocityLawIK: any resolved-rate law ``qdot = law(q, v)`` as a drop-in IK controller."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from irb_drake.control.feedback import pose_error
from irb_drake.control.saturation import saturate_increments
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.systems._cache import declare_cached

VelocityLaw = Callable[[np.ndarray, np.ndarray], np.ndarray]


class VelocityLawIK(LeafSystem):
    """A swappable inverse-kinematics controller with the ports of ``DampedLeastSquaresIK``.

    .. code-block:: text

        joint_positions     (6) ──>┌──────────────┐──> joint_increments       (6) [rad]
        desired_position    (3) ──>│ <name>       │──> joint_velocity_command (6) [rad/s]
        desired_orientation (9) ──>│ qdot =       │
        desired_velocity    (6) ──>│  law(q, v)   │
                                   └──────────────┘

    Each period: ``v = v_d + K e`` (``K = feedback_gain * I``, e of paper eq. 26),
    ``qdot = law(q, v)``, then the increment ``T qdot`` limited to the joint speed
    limits and range (non-finite commands become zero).
    """

    def __init__(
        self,
        name: str,
        law: VelocityLaw,
        *,
        feedback_gain: float = 0.0,
        period_s: float = CONTROL_PERIOD_S,
        model: KinematicModel = IRB2000_KINEMATICS,
    ):
        super().__init__()
        self.set_name(name)
        self._law = law
        self._gain = float(feedback_gain)
        self._period_s = float(period_s)
        self._model = model
        self._q = self.DeclareVectorInputPort("joint_positions", 6)
        self._p_d = self.DeclareVectorInputPort("desired_position", 3)
        self._R_d = self.DeclareVectorInputPort("desired_orientation", 9)
        self._v_d = self.DeclareVectorInputPort("desired_velocity", 6)
        inputs = {self._q.ticket(), self._p_d.ticket(), self._R_d.ticket(), self._v_d.ticket()}
        self._dq = declare_cached(self, "joint increments", self._increments, inputs)  # one law call per cycle
        deps = {self._dq.ticket()}
        self.DeclareVectorOutputPort("joint_increments", 6, self._calc_increments, prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("joint_velocity_command", 6, self._calc_velocity, prerequisites_of_calc=deps)

    def _increments(self, context: Context) -> np.ndarray:
        q = self._q.Eval(context)
        v = np.array(self._v_d.Eval(context))
        if self._gain:
            p, R, _ = self._model.pose_and_jacobian(q)
            e = np.empty(6)
            pose_error(p, R, np.array(self._p_d.Eval(context)), np.array(self._R_d.Eval(context)).reshape(3, 3), e)
            v += self._gain * e
        qdot = np.asarray(self._law(q, v), dtype=float)
        if not np.all(np.isfinite(qdot)):
            qdot = np.zeros(6)
        m, n = self._model, len(q)
        dq = np.empty(n)
        flags = np.empty(n, np.uint8), np.empty(n, np.uint8)
        saturate_increments(
            np.asarray(q, dtype=float),
            qdot * self._period_s,
            self._period_s,
            m.lower_limits_rad,
            m.upper_limits_rad,
            m.speed_limits_rad_s,
            dq,
            *flags,
        )
        return dq

    def _calc_increments(self, context: Context, output: BasicVector):
        output.SetFromVector(self._dq.Eval(context))

    def _calc_velocity(self, context: Context, output: BasicVector):
        output.SetFromVector(self._dq.Eval(context) / self._period_s)
