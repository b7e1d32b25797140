"""DampedLeastSquaresIntegrator: the paper's controller with the ports and the API of Drake's differential-IK
integrator."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from irb_drake.control import layout
from irb_drake.control.cycle import IKCycle
from irb_drake.loop.ik_step import DampedLeastSquares, cycle_of, telemetry_size
from irb_drake.loop.tracking_status import (
    IKStatus,
    error_in_tolerances,
    next_stall_state,
    start_stall_state,
    status_of,
)
from irb_drake.systems._cycle_ports import declare_cycle_ports, declare_weight_port
from irb_drake.systems.damped_least_squares_arguments import bind_arguments, check_frames_and_step, parameters_of
from irb_drake.systems.damped_least_squares_parameters import DampedLeastSquaresParameters

if TYPE_CHECKING:
    from pydrake.multibody.plant import MultibodyPlant

_LOG = logging.getLogger("irb_drake")

#: The previous desired pose, kept for the velocity by finite difference: p_d (3), R_d row-major (9), 1 once seen.
_PREVIOUS_POSE_SIZE = 13


def _state_groups(sizes: dict[str, int], *, one_group: bool) -> dict[str, tuple[int, slice]]:
    """Where each field of the state lies: its discrete state group and its place in it.  The fields follow one
    another in the order of ``sizes``; the first (the positions) is a group of its own unless ``one_group``."""
    where, group, start = {}, 0, 0
    for field, size in sizes.items():
        where[field] = (group, slice(start, start + size))
        start += size
        if field == "positions" and not one_group:
            group, start = 1, 0
    return where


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
    are :class:`~irb_drake.systems.damped_least_squares_parameters.DampedLeastSquaresParameters` (their defaults
    are listed there), :class:`~irb_drake.io.parameters.IKParameters` (the law, with those defaults for the
    rest), or Drake's ``DifferentialInverseKinematicsParameters``, whose limits, nominal posture, centering gain and
    time step are mapped, and what the law does not use is stored and logged in one line.  As in Drake, the
    integrator keeps its own copy (:meth:`get_parameters`, :meth:`get_mutable_parameters`), bound to the plant's
    sizes, and its time step is ``time_step``.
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
        bound = bind_arguments(args, kwargs).arguments
        frame_A = bound.get("frame_A", robot.world_frame())
        frame_E, time_step = bound["frame_E"], bound["time_step"]
        check_frames_and_step(robot, frame_A, frame_E, time_step)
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
        self._parameters, notes = parameters_of(bound["parameters"])
        if notes:
            _LOG.warning("DampedLeastSquaresIntegrator: from Drake's parameters, not mapped: %s", "; ".join(notes))
        self._parameters.set_time_step(float(time_step))
        self._parameters.bind(robot.num_positions(), robot.num_velocities(), self.model.num_joints)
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

        self._declare_state(n, nq)
        state = {self.xd_ticket()}
        first = ("joint_velocity_command", "singular_value_estimates", "damping")
        declare_cycle_ports(self, first, n, self._period_s, self._last_values, state)
        declare_weight_port(
            self, lambda context: self._state(context, "estimate"), lambda e: self._scheme.wrist_weight(e)
        )
        later = ("feedback_shaping", "fault", "estimate_crossing", "pose_error", "weighting_direction")
        declare_cycle_ports(self, later, n, self._period_s, self._last_values, state)
        self.DeclareVectorOutputPort("status", 1, self._calc_status, prerequisites_of_calc=state)

        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._period_s, offset_sec=0.0, update=self._update)

    def _declare_state(self, n: int, nq: int) -> None:
        """The state, as Drake's integrator has it: the positions in a group of their own, and a second group (for
        Drake, the last status) that makes the logging of changes possible; or, logging every step, one group, a
        difference equation of period time_step (IsDifferenceEquationSystem).  Then ``joint_positions``."""
        sizes = {
            "positions": nq,
            "estimate": layout.estimate_size(n),
            "previous": _PREVIOUS_POSE_SIZE,
            "last": layout.result_size(n),
            "stall": len(start_stall_state()),
        }
        self._where = _state_groups(sizes, one_group=self._log_every_stall)
        initial = {"positions": self.model.default_positions, "stall": start_stall_state()}
        sizes_of = [max(part.stop for g, part in self._where.values() if g == group) for group in self._groups()]
        groups = [
            self.DeclareDiscreteState(value) for value in self._with_fields(initial, lambda g: np.zeros(sizes_of[g]))
        ]
        if not self._log_every_stall:  # the positions are a group of their own
            self.DeclareStateOutputPort("joint_positions", groups[0])
        else:
            self.DeclareVectorOutputPort(
                "joint_positions",
                nq,
                lambda context, out: out.SetFromVector(self._state(context, "positions")),
                prerequisites_of_calc={self.xd_ticket()},
            )

    # --- Drake's API --------------------------------------------------------------------------------------------
    def get_parameters(self) -> DampedLeastSquaresParameters:
        """The parameters the integrator runs with (its own copy)."""
        return self._parameters

    def get_mutable_parameters(self) -> DampedLeastSquaresParameters:
        """The same object, to change: the next step runs with the change (the time step stays)."""
        return self._parameters

    def ForwardKinematics(self, context: Context) -> RigidTransform:
        """``X_AE`` at the integrated positions of ``context``."""
        q = self.model.controlled_positions(self._state(context, "positions"))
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
        q_all = np.asarray(positions, dtype=float).reshape(-1)
        size = self._where["positions"][1].stop - self._where["positions"][1].start
        if q_all.shape != (size,) or not np.all(np.isfinite(q_all)):
            raise ValueError(f"positions must be {size} finite values (all the plant's), got {positions!r}")
        q = self.model.controlled_positions(q_all)
        fields = {
            "positions": q_all,
            "estimate": self._scheme.start(q),
            "previous": np.zeros(_PREVIOUS_POSE_SIZE),
            "stall": start_stall_state(),
        }
        for group, value in enumerate(self._with_fields(fields, lambda g: context.get_discrete_state(g).get_value())):
            context.SetDiscreteState(group, value)

    def _groups(self) -> range:
        """The discrete state groups, 0, 1, ..."""
        return range(max(g for g, _ in self._where.values()) + 1)

    def _with_fields(self, fields: dict, start_of) -> list[np.ndarray]:
        """Each state group's values, in order: a copy of ``start_of(group)`` with ``fields`` written into it."""
        groups = []
        for group in self._groups():
            value = np.array(start_of(group), dtype=float)
            for field, (g, part) in self._where.items():
                if g == group and field in fields:
                    value[part] = fields[field]
            groups.append(value)
        return groups

    def _state(self, context: Context, field: str) -> np.ndarray:
        """A field of the state (a read-only view)."""
        group, part = self._where[field]
        return context.get_discrete_state(group).get_value()[part]

    def _set(self, discrete_state: DiscreteValues, field: str, value) -> None:
        group, part = self._where[field]
        discrete_state.get_mutable_vector(group).get_mutable_value()[part] = value

    def _last_values(self, context: Context) -> np.ndarray:
        """The last step's result, then the estimate: as a controller's telemetry."""
        return np.concatenate([self._state(context, "last"), self._state(context, "estimate")])

    def last_cycle(self, context: Context) -> IKCycle:
        """The diagnostics of the step that produced the current state (all zero before the first)."""
        return cycle_of(self._scheme, self._last_values(context))

    def status(self, context: Context) -> IKStatus:
        """The controller's status after the step that produced the current state."""
        cycle = self.last_cycle(context)
        estimate = self._state(context, "estimate")
        sigma6 = layout.read_field(layout.ESTIMATE_FIELDS, "sigma6", estimate, self.model.num_joints)
        return status_of(
            self._state(context, "stall"), cycle.fault, cycle.command_limited, sigma6, self._parameters.get_ik().epsilon
        )

    def _calc_status(self, context: Context, out: BasicVector):
        out.SetFromVector([float(self.status(context))])

    def _measured(self, context: Context) -> np.ndarray:
        """All the plant's positions the step starts from: measured or integrated."""
        q_all = self._state(context, "positions")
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
        self._set(discrete_state, "estimate", self._scheme.start(q))

    def _update(self, context: Context, discrete_state: DiscreteValues):
        q_all = self._measured(context)
        q = self.model.controlled_positions(q_all)
        X = self._desired(context, q)
        p_d, R_d = np.array(X.translation()), np.array(X.rotation().matrix())
        previous = self._state(context, "previous")
        finite = bool(np.all(np.isfinite(p_d)) and np.all(np.isfinite(R_d)))
        v_d = np.zeros(6) if finite else np.full(6, np.nan)  # a non-finite target: the law's fault gate refuses it
        if finite and previous[12] > 0.5:
            v_d[:3] = (p_d - previous[:3]) / self._period_s
            turn = RotationMatrix(R_d @ previous[3:12].reshape(3, 3).T).ToAngleAxis()
            v_d[3:] = turn.axis() * turn.angle() / self._period_s
        scheme = self._scheme_now()
        telemetry = np.empty(telemetry_size(scheme))
        scheme.step(q, p_d, R_d, v_d, self._state(context, "estimate"), telemetry)
        cycle = cycle_of(scheme, telemetry)
        # Refused inputs (a non-finite measurement or target) hold the state: the positions stay the integrated
        # ones, and the law has held its estimate; the status says FAULT.
        if cycle.fault == 0:
            held = q_all if np.all(np.isfinite(q_all)) else self._state(context, "positions")  # the other joints
            self._set(discrete_state, "positions", self.model.with_controlled(held, q + cycle.joint_increments))
        self._set(discrete_state, "estimate", cycle.estimate)
        if finite:
            self._set(discrete_state, "previous", np.concatenate([p_d, R_d.reshape(9), [1.0]]))
        self._set(discrete_state, "last", cycle.result)
        was = self._state(context, "stall")
        stall = next_stall_state(was, cycle.pose_error, v_d if finite else np.zeros(6), self._period_s)
        self._set(discrete_state, "stall", stall)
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
