"""DampedLeastSquaresIntegrator: the paper's controller with the ports and the API of Drake's differential-IK
integrator."""

from __future__ import annotations

import copy
import inspect
import logging
from collections.abc import Sequence
from numbers import Real
from typing import TYPE_CHECKING

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from irb_drake.control import layout
from irb_drake.control.cycle import IKCycle
from irb_drake.io.integrator_parameters import DampedLeastSquaresParameters
from irb_drake.io.parameters import IKParameters
from irb_drake.loop.ik_step import DampedLeastSquares, cycle_of, telemetry_size
from irb_drake.loop.tracking_status import (
    IKStatus,
    error_in_tolerances,
    next_stall_state,
    start_stall_state,
    status_of,
)
from irb_drake.systems._cycle_ports import declare_cycle_ports, declare_weight_port

if TYPE_CHECKING:
    from pydrake.multibody.plant import MultibodyPlant

_LOG = logging.getLogger("irb_drake")

#: The previous desired pose, kept for the velocity by finite difference: p_d (3), R_d row-major (9), 1 once seen.
_PREVIOUS_POSE_SIZE = 13

_P = inspect.Parameter
_LATER = (
    _P("time_step", _P.POSITIONAL_OR_KEYWORD),
    _P("parameters", _P.POSITIONAL_OR_KEYWORD, default=None),
    _P("robot_context", _P.POSITIONAL_OR_KEYWORD, default=None),
    _P("log_only_when_result_state_changes", _P.POSITIONAL_OR_KEYWORD, default=True),
)
#: Drake's two constructor forms, after ``robot``.
_WITH_FRAME_A = inspect.Signature(
    [_P("frame_A", _P.POSITIONAL_OR_KEYWORD), _P("frame_E", _P.POSITIONAL_OR_KEYWORD), *_LATER]
)
_IN_WORLD = inspect.Signature([_P("frame_E", _P.POSITIONAL_OR_KEYWORD), *_LATER])


def _bind(args: tuple, kwargs: dict) -> inspect.BoundArguments:
    """Drake's arguments, either form, positional or by keyword."""
    with_A = "frame_A" in kwargs or (len(args) >= 2 and not isinstance(args[1], Real))
    signature = _WITH_FRAME_A if with_A else _IN_WORLD
    try:
        bound = signature.bind(*args, **kwargs)
    except TypeError as error:
        raise TypeError(
            f"DampedLeastSquaresIntegrator(): {error}; expected (robot, [frame_A,] frame_E, time_step[, parameters, "
            "robot_context, log_only_when_result_state_changes]), as Drake's integrator"
        ) from None
    bound.apply_defaults()
    return bound


def _parameters(given) -> tuple[DampedLeastSquaresParameters, list[str]]:
    """Ours (copied), from :class:`IKParameters`, or from Drake's ``DifferentialInverseKinematicsParameters``."""
    if given is None:
        return DampedLeastSquaresParameters(), []
    if isinstance(given, DampedLeastSquaresParameters):
        return copy.copy(given), []
    if isinstance(given, IKParameters):
        return DampedLeastSquaresParameters(given), []
    if hasattr(given, "get_joint_centering_gain"):
        return DampedLeastSquaresParameters.from_drake(given)
    raise TypeError(
        "parameters: expected DampedLeastSquaresParameters, IKParameters or Drake's "
        f"DifferentialInverseKinematicsParameters, got {type(given).__name__}"
    )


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
                                                                   weighting_direction (6), status (1)

    Constructed as Drake's integrator, in either of its forms, by position or keyword:
    ``(robot, frame_A, frame_E, time_step, parameters=None, robot_context=None,
    log_only_when_result_state_changes=True)``, or without ``frame_A`` (then the world frame).  ``parameters``
    are :class:`~irb_drake.io.integrator_parameters.DampedLeastSquaresParameters` (their defaults are listed
    there), :class:`~irb_drake.io.parameters.IKParameters` (the law, with those defaults for the rest), or Drake's
    ``DifferentialInverseKinematicsParameters``, whose limits, nominal posture, centering gain and time step
    are mapped, and what cannot be mapped is logged in one line.  As in Drake, the integrator keeps its own copy
    (:meth:`get_parameters`, :meth:`get_mutable_parameters`) and its time step is ``time_step``.
    ``robot_context`` is the plant's context for the kinematics (its held positions stay).  The keywords
    ``joints``, ``wrist_joints`` and ``speed_limits_rad_s`` choose the controlled joints
    (:meth:`~irb_drake.model.plant_kinematics.PlantKinematics.from_plant`).

    Connect one of ``X_AE_desired`` and ``X_WE_desired`` (deprecated, as in Drake 1.51: it warns once).
    ``robot_state`` and ``use_robot_state`` are optional; when ``use_robot_state`` is true the step starts from
    the measured positions of ``robot_state`` instead of the integrated ones.

    State (discrete): all the plant's positions (the controlled joints integrate; the others are
    held as :meth:`SetPositions` left them), the singular-value estimate, the previous desired pose,
    the last cycle's diagnostics and the stall detector (:mod:`irb_drake.loop.tracking_status`).
    ``joint_positions``, ``status`` and the diagnostics ports read the state only, so, as with Drake's
    integrator, no output depends directly on an input.

    Each step, at ``t_k = k T``: the desired velocity is the finite difference of the desired pose,
    ``v_d = [(p_d[k] - p_d[k-1]) / T; log(R_d[k] R_d[k-1]^T) / T]`` (zero at the first step), and
    :func:`irb_drake.control.cycle.dls_cycle` gives the increment, within the speed limits and the
    joint ranges: ``q[k+1] = q[k] + dq``.  The pose error ``e`` closes the loop through the gain K, shaped
    by rho (eq. 27) along the near-degenerate directions only by default, so a reachable target is reached
    from inside the singular region too; the paper's law shapes all of it (``shaped_feedback="all"``).
    ``status`` is an :class:`~irb_drake.loop.tracking_status.IKStatus`; the step logs one line when the
    controller stalls and one when it recovers (every stalled step, with
    ``log_only_when_result_state_changes=False``).  The diagnostics are those of the step that produced the
    current state.
    """

    def __init__(
        self,
        robot: MultibodyPlant,
        *args,
        joints: Sequence[str] | None = None,
        wrist_joints: Sequence[str] | None = None,
        speed_limits_rad_s: Sequence[float] | None = None,
        **kwargs,
    ):
        super().__init__()
        bound = _bind(args, kwargs).arguments
        frame_A = bound.get("frame_A", robot.world_frame())
        frame_E, time_step = bound["frame_E"], bound["time_step"]
        if frame_E.index() == frame_A.index():
            raise ValueError(f"frame_E must differ from frame_A: both are {frame_E.name()!r}")
        if not (isinstance(time_step, Real) and np.isfinite(time_step) and time_step > 0):
            raise ValueError(f"time_step must be a positive number of seconds, got {time_step!r}")
        from irb_drake.model.plant_kinematics import PlantKinematics  # MultibodyPlant, loaded when first needed

        self.model = PlantKinematics.from_plant(
            robot,
            frame_A,
            frame_E,
            joints=joints,
            wrist_joints=wrist_joints,
            speed_limits_rad_s=speed_limits_rad_s,
            context=bound["robot_context"],
        )
        self._parameters, notes = _parameters(bound["parameters"])
        if notes:
            _LOG.warning("DampedLeastSquaresIntegrator: from Drake's parameters, not mapped: %s", "; ".join(notes))
        self._parameters.set_time_step(float(time_step))
        self._log_every_stall = not bound["log_only_when_result_state_changes"]
        self._frame_A, self._frame_E = frame_A, frame_E
        self._period_s = float(time_step)
        self._revision = -1
        self._scheme_now()
        n, nq = self.model.num_joints, robot.num_positions()

        self._X_AE = self.DeclareAbstractInputPort("X_AE_desired", AbstractValue.Make(RigidTransform()))
        self._X_WE = self.DeclareAbstractInputPort("X_WE_desired", AbstractValue.Make(RigidTransform()))
        self._robot_state = self.DeclareVectorInputPort("robot_state", nq + robot.num_velocities())
        self._use_robot_state = self.DeclareAbstractInputPort("use_robot_state", AbstractValue.Make(False))
        self._warned_deprecated = False

        self._positions = self.DeclareDiscreteState(self.model.default_positions)
        self._estimate = self.DeclareDiscreteState(layout.estimate_size(n))
        self._previous = self.DeclareDiscreteState(_PREVIOUS_POSE_SIZE)
        self._last = self.DeclareDiscreteState(layout.result_size(n))
        self._stall = self.DeclareDiscreteState(start_stall_state())
        self.DeclareStateOutputPort("joint_positions", self._positions)

        state = {self.xd_ticket()}
        first = ("joint_velocity_command", "singular_value_estimates", "damping")
        declare_cycle_ports(self, first, n, self._period_s, self._last_values, state)
        declare_weight_port(self, self._estimate, lambda estimate: self._scheme.wrist_weight(estimate))
        later = ("feedback_shaping", "fault", "estimate_crossing", "pose_error", "weighting_direction")
        declare_cycle_ports(self, later, n, self._period_s, self._last_values, state)
        self.DeclareVectorOutputPort("status", 1, self._calc_status, prerequisites_of_calc=state)

        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._period_s, offset_sec=0.0, update=self._update)

    # --- Drake's API --------------------------------------------------------------------------------------------
    def get_parameters(self) -> DampedLeastSquaresParameters:
        """The parameters the integrator runs with (its own copy)."""
        return self._parameters

    def get_mutable_parameters(self) -> DampedLeastSquaresParameters:
        """The same object, to change: the next step runs with the change (the time step stays)."""
        return self._parameters

    def ForwardKinematics(self, context: Context) -> RigidTransform:
        """``X_AE`` at the integrated positions of ``context``."""
        q_all = context.get_discrete_state(self._positions).get_value()
        q = self.model.controlled_positions(q_all)
        X_WA = self.model.frame_pose_in_world(q, self._frame_A)
        return X_WA.inverse() @ self.model.frame_pose_in_world(q, self._frame_E)

    def GetInputPort(self, port_name: str):
        port = super().GetInputPort(port_name)
        self._warn_if_deprecated(port)
        return port

    def get_input_port(self, *args, **kwargs):
        port = super().get_input_port(*args, **kwargs)
        self._warn_if_deprecated(port)
        return port

    def _warn_if_deprecated(self, port) -> None:
        if port.get_name() == "X_WE_desired" and not self._warned_deprecated:
            self._warned_deprecated = True
            _LOG.warning(
                "InputPort[%d] (X_WE_desired) of System %s (DampedLeastSquaresIntegrator) is deprecated: Use the "
                "`X_AE_desired` input port instead.",
                port.get_index(),
                self.GetSystemPathname(),
            )

    def _scheme_now(self) -> DampedLeastSquares:
        """The scheme of the current parameters, rebuilt when they changed."""
        params = self._parameters
        if params.revision != self._revision:
            if params.get_time_step() != self._period_s:
                raise ValueError(
                    f"the time step is fixed at construction ({self._period_s} s); "
                    f"the parameters now say {params.get_time_step()} s"
                )
            self._scheme = DampedLeastSquares(
                params.cycle_settings(self.model), self.model, self._period_s, limits=params.limits(self.model)
            )
            self._revision = params.revision
        return self._scheme

    def SetPositions(self, context: Context, positions: np.ndarray) -> None:
        """Set the integrated positions (all the plant's), and restart the estimate from an SVD there."""
        q_all = np.asarray(positions, dtype=float)
        context.SetDiscreteState(self._positions, q_all)
        q = self.model.controlled_positions(q_all)
        context.SetDiscreteState(self._estimate, self._scheme.start(q))
        context.SetDiscreteState(self._previous, np.zeros(_PREVIOUS_POSE_SIZE))
        context.SetDiscreteState(self._stall, start_stall_state())

    def _last_values(self, context: Context) -> np.ndarray:
        """The last step's result, then the estimate: as a controller's telemetry."""
        xd = context.get_discrete_state
        return np.concatenate([xd(self._last).get_value(), xd(self._estimate).get_value()])

    def last_cycle(self, context: Context) -> IKCycle:
        """The diagnostics of the step that produced the current state (all zero before the first)."""
        return cycle_of(self._scheme, self._last_values(context))

    def status(self, context: Context) -> IKStatus:
        """The controller's status after the step that produced the current state."""
        xd = context.get_discrete_state
        cycle = self.last_cycle(context)
        sigma6 = layout.read_field(
            layout.ESTIMATE_FIELDS, "sigma6", xd(self._estimate).get_value(), self.model.num_joints
        )
        return status_of(xd(self._stall).get_value(), cycle.command_limited, sigma6, self._parameters.get_ik().epsilon)

    def _calc_status(self, context: Context, out: BasicVector):
        out.SetFromVector([float(self.status(context))])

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
        scheme = self._scheme_now()
        telemetry = np.empty(telemetry_size(scheme))
        scheme.step(q, p_d, R_d, v_d, estimate, telemetry)
        cycle = cycle_of(scheme, telemetry)
        discrete_state.set_value(self._positions, self.model.with_controlled(q_all, q + cycle.joint_increments))
        discrete_state.set_value(self._estimate, cycle.estimate)
        discrete_state.set_value(self._previous, np.concatenate([p_d, R_d.reshape(9), [1.0]]))
        discrete_state.set_value(self._last, cycle.result)
        was = context.get_discrete_state(self._stall).get_value()
        stall = next_stall_state(was, cycle.pose_error, v_d, self._period_s)
        discrete_state.set_value(self._stall, stall)
        self._log_stall(context.get_time(), was[2] > 0.5, stall[2] > 0.5, cycle.pose_error)

    def _log_stall(self, time_s: float, was_stalled: bool, stalled: bool, pose_error: np.ndarray) -> None:
        """One line when the controller stalls and one when it recovers, as Drake logs "stuck"."""

        def where() -> str:  # formatted only for a line that is logged
            return (
                f"at t = {time_s:.3f} s: pose error {np.linalg.norm(pose_error[:3]) * 1e3:.1f} mm, "
                f"{np.linalg.norm(pose_error[3:6]):.4f} rad"
            )

        if stalled and (not was_stalled or self._log_every_stall):
            _LOG.warning(
                "%s is stalled %s (%.0f tolerances), not shrinking",
                self.get_name(),
                where(),
                error_in_tolerances(pose_error),
            )
        elif was_stalled and not stalled:
            _LOG.info("%s recovered %s", self.get_name(), where())
