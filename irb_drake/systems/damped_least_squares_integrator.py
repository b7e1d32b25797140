"""DampedLeastSquaresIntegrator: the paper's controller with the ports of Drake's differential-IK integrator."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from irb_drake.control import layout
from irb_drake.control.cycle import IKCycle
from irb_drake.io.parameters import IKParameters
from irb_drake.loop.scheme import DampedLeastSquares, cycle_of, telemetry_size
from irb_drake.systems._cycle_ports import declare_cycle_ports, declare_weight_port

if TYPE_CHECKING:
    from pydrake.multibody.plant import MultibodyPlant

#: The controller's parameters when none are given: Trajectory 1's, with the paper's feedback gain K = 12 1/s.
DEFAULT_PARAMETERS = IKParameters(feedback_gain=12.0)


#: The previous desired pose, kept for the velocity by finite difference: p_d (3), R_d row-major (9), 1 once seen.
_PREVIOUS_POSE_SIZE = 13


class DampedLeastSquaresIntegrator(LeafSystem):
    """A drop-in for Drake's ``DifferentialInverseKinematicsIntegrator``, with the paper's law inside
    (``docs/method.md`` sections 3-6 and 8).

    .. code-block:: text

        X_AE_desired    (RigidTransform) ──>┌──────────────────┐──> joint_positions          (plant positions)
        X_WE_desired    (RigidTransform) ──>│                  │──> joint_velocity_command   (n) [rad/s]
        robot_state     (plant q, v)    ──>│    integrator    │──> singular_value_estimates (2) sigma5, sigma6
        use_robot_state (bool)          ──>└──────────────────┘──> damping (1) lambda, wrist_weight (1) w,
                                                                   feedback_shaping (1) rho, fault (1),
                                                                   estimate_crossing (1), pose_error (6),
                                                                   weighting_direction (6)

    Constructed like Drake's integrator: a MultibodyPlant, the frames ``A`` (default: world) and
    ``E``, the time step T and parameters (here :class:`~irb_drake.io.parameters.IKParameters`).
    Connect one of ``X_AE_desired`` and ``X_WE_desired``.  ``robot_state`` and ``use_robot_state``
    are optional; when ``use_robot_state`` is true the step starts from the measured positions of
    ``robot_state`` instead of the integrated ones.

    State (discrete): all the plant's positions (the controlled joints integrate; the others are
    held as :meth:`SetPositions` left them), the singular-value estimate, the previous desired pose
    and the last cycle's diagnostics.  ``joint_positions`` and the diagnostics ports read the state
    only, so, as with Drake's integrator, no output depends directly on an input.

    Each step, at ``t_k = k T``: the desired velocity is the finite difference of the desired pose,
    ``v_d = [(p_d[k] - p_d[k-1]) / T; log(R_d[k] R_d[k-1]^T) / T]`` (zero at the first step), and
    :func:`irb_drake.control.cycle.dls_cycle` gives the increment, within the speed limits and the
    joint ranges: ``q[k+1] = q[k] + dq``.  The pose error ``e`` closes the loop through the gain K
    shaped by rho (eq. 27); the first step has no feedforward, so a motion already under way at
    t = 0 leaves a lag of one step's motion that only the feedback removes (none inside the
    singular region, where rho = 0).  The diagnostics are those of the step that produced the current state.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        *frames_and_step,
        joints: Sequence[str] | None = None,
        wrist_joints: Sequence[str] | None = None,
        speed_limits_rad_s: Sequence[float] | None = None,
    ):
        """``(plant, frame_A, frame_E, time_step[, parameters])`` or, with A the world, ``(plant, frame_E,
        time_step[, parameters])``, as Drake's integrator; ``parameters`` are
        :class:`~irb_drake.io.parameters.IKParameters` (default :data:`DEFAULT_PARAMETERS`), and the
        keywords are those of :meth:`~irb_drake.model.plant_kinematics.PlantKinematics.from_plant`."""
        super().__init__()
        if len(frames_and_step) > 1 and isinstance(frames_and_step[1], float | int):
            frames_and_step = (plant.world_frame(), *frames_and_step)
        if not 3 <= len(frames_and_step) <= 4:
            raise TypeError("expected (plant, [frame_A,] frame_E, time_step[, parameters])")
        frame_A, frame_E, time_step = frames_and_step[:3]
        parameters = frames_and_step[3] if len(frames_and_step) == 4 else DEFAULT_PARAMETERS
        from irb_drake.model.plant_kinematics import PlantKinematics  # MultibodyPlant, loaded when first needed

        self.model = PlantKinematics.from_plant(
            plant, frame_A, frame_E, joints=joints, wrist_joints=wrist_joints, speed_limits_rad_s=speed_limits_rad_s
        )
        self.params = parameters
        self._frame_A = frame_A
        self._period_s = float(time_step)
        self._scheme = DampedLeastSquares(parameters.cycle_settings(self.model.wrist_joints), self.model, time_step)
        n, nq = self.model.num_joints, plant.num_positions()

        self._X_AE = self.DeclareAbstractInputPort("X_AE_desired", AbstractValue.Make(RigidTransform()))
        self._X_WE = self.DeclareAbstractInputPort("X_WE_desired", AbstractValue.Make(RigidTransform()))
        self._robot_state = self.DeclareVectorInputPort("robot_state", nq + plant.num_velocities())
        self._use_robot_state = self.DeclareAbstractInputPort("use_robot_state", AbstractValue.Make(False))

        self._positions = self.DeclareDiscreteState(self.model.default_positions)
        self._estimate = self.DeclareDiscreteState(layout.estimate_size(n))
        self._previous = self.DeclareDiscreteState(_PREVIOUS_POSE_SIZE)
        self._last = self.DeclareDiscreteState(layout.result_size(n))
        self.DeclareStateOutputPort("joint_positions", self._positions)

        state = {self.xd_ticket()}
        first = ("joint_velocity_command", "singular_value_estimates", "damping")
        declare_cycle_ports(self, first, n, self._period_s, self._last_values, state)
        declare_weight_port(self, self._estimate, self._scheme.wrist_weight)
        later = ("feedback_shaping", "fault", "estimate_crossing", "pose_error", "weighting_direction")
        declare_cycle_ports(self, later, n, self._period_s, self._last_values, state)

        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._period_s, offset_sec=0.0, update=self._update)

    def SetPositions(self, context: Context, positions: np.ndarray) -> None:
        """Set the integrated positions (all the plant's), and restart the estimate from an SVD there."""
        q_all = np.asarray(positions, dtype=float)
        context.SetDiscreteState(self._positions, q_all)
        q = self.model.controlled_positions(q_all)
        context.SetDiscreteState(self._estimate, self._scheme.start(q))
        context.SetDiscreteState(self._previous, np.zeros(_PREVIOUS_POSE_SIZE))

    def _last_values(self, context: Context) -> np.ndarray:
        """The last step's result, then the estimate: as a controller's telemetry."""
        xd = context.get_discrete_state
        return np.concatenate([xd(self._last).get_value(), xd(self._estimate).get_value()])

    def last_cycle(self, context: Context) -> IKCycle:
        """The diagnostics of the step that produced the current state (all zero before the first)."""
        return cycle_of(self._scheme, self._last_values(context))

    def _measured(self, context: Context) -> np.ndarray:
        """All the plant's positions the step starts from: measured or integrated."""
        q_all = context.get_discrete_state(self._positions).get_value()
        if self._use_robot_state.HasValue(context) and self._use_robot_state.Eval(context):
            q_all = self._robot_state.Eval(context)[: len(q_all)]
        return np.array(q_all, dtype=float)

    def _desired(self, context: Context, q_rad: np.ndarray) -> RigidTransform:
        if self._X_AE.HasValue(context):
            return self._X_AE.Eval(context)
        X_WE = self._X_WE.Eval(context)  # Drake's port fails here, in one line, when neither is connected
        return self.model.frame_pose_in_world(q_rad, self._frame_A).inverse() @ X_WE

    def _initialize(self, context: Context, discrete_state: DiscreteValues):
        q = self.model.controlled_positions(self._measured(context))
        discrete_state.set_value(self._estimate, self._scheme.start(q))

    def _update(self, context: Context, discrete_state: DiscreteValues):
        q_all = self._measured(context)
        q = self.model.controlled_positions(q_all)
        X = self._desired(context, q)
        p_d, R_d = np.array(X.translation()), np.array(X.rotation().matrix())
        previous = context.get_discrete_state(self._previous).get_value()
        v_d = np.zeros(6)
        if previous[12] > 0.5:
            v_d[:3] = (p_d - previous[:3]) / self._period_s
            turn = RotationMatrix(R_d @ previous[3:12].reshape(3, 3).T).ToAngleAxis()
            v_d[3:] = turn.axis() * turn.angle() / self._period_s
        estimate = context.get_discrete_state(self._estimate).get_value()
        telemetry = np.empty(telemetry_size(self._scheme))
        self._scheme.step(q, p_d, R_d, v_d, estimate, telemetry)
        cycle = cycle_of(self._scheme, telemetry)
        discrete_state.set_value(self._positions, self.model.with_controlled(q_all, q + cycle.joint_increments))
        discrete_state.set_value(self._estimate, cycle.estimate)
        discrete_state.set_value(self._previous, np.concatenate([p_d, R_d.reshape(9), [1.0]]))
        discrete_state.set_value(self._last, cycle.result)
