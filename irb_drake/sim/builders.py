"""Wire the case-study Diagram: trajectory source, DLS controller, servo, loggers.

The wiring and the timing of a period are drawn in ``docs/architecture.md`` ("The case Diagram and its
timing"): sample k of every log is ``(q[k], dq[k], ...)``, what the cycle at ``t_k = k T`` saw and computed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem, OutputPort
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, Multiplexer, VectorLogSink

from irb_drake.control import layout
from irb_drake.io.cases import Case
from irb_drake.io.log_signals import log_array
from irb_drake.io.parameters import IKParameters
from irb_drake.io.servo_spec import IDEAL_SERVO, ServoSpec
from irb_drake.loop import telemetry
from irb_drake.loop.telemetry import controller_size, diagram_signals
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.systems import (
    CartesianTrajectorySource,
    DampedLeastSquaresIK,
    IKController,
    JointIncrementServo,
    SingularValueMonitor,
)

DESIRED_MOTION_PORTS = ("desired_position", "desired_orientation", "desired_velocity")

#: The systems whose telemetry the case Diagram stacks, in this order (the keys of :func:`port_sizes` and
#: of :func:`irb_drake.loop.telemetry.split`'s parts), and the output port that is each one's telemetry.
TELEMETRY_PORTS = {
    "source": "telemetry",
    "controller": "telemetry",
    "servo": "telemetry",
}


def port_sizes(systems: dict) -> dict[str, int]:
    """The length of each system's telemetry port (``systems`` keyed as :data:`TELEMETRY_PORTS`), in that order."""
    return {key: systems[key].GetOutputPort(port).size() for key, port in TELEMETRY_PORTS.items()}


#: The pieces of the controller's telemetry that other systems of a case Diagram read (the servo its
#: increments, the monitor the weighting), cut out by a C++ ``Demultiplexer`` (:func:`controller_cut`).
CONTROLLER_PIECES = ("joint_increments", "wrist_weight", "weighting_direction")


def controller_cut(n: int) -> tuple[list[int], dict[str, int]]:
    """Sizes that cut the controller's telemetry into consecutive pieces, and which piece is each of
    :data:`CONTROLLER_PIECES` (its output index on the ``Demultiplexer``)."""
    slices = layout.result_slices(n)
    cut: list[int] = []
    index: dict[str, int] = {}
    at = 0
    for name in sorted(CONTROLLER_PIECES, key=lambda name: slices[name].start):
        part = slices[name]
        if part.start > at:
            cut.append(part.start - at)
        index[name] = len(cut)
        cut.append(part.stop - part.start)
        at = part.stop
    if controller_size(n) > at:
        cut.append(controller_size(n) - at)
    return cut, index


@dataclass
class IKLoop:
    """The controller and servo of one closed loop, wired to each other.

    ``controller_outputs`` holds the controller's ports that other systems read
    (:data:`~irb_drake.loop.CONTROLLER_PIECES`): for a :class:`DampedLeastSquaresIK`, the
    outputs of a C++ ``Demultiplexer`` of its ``telemetry``, which cost no call into Python; otherwise
    its own ports of those names.
    """

    controller: LeafSystem
    servo: JointIncrementServo
    controller_outputs: dict[str, OutputPort]


def add_ik_loop(
    builder: DiagramBuilder,
    controller: LeafSystem,
    q0_rad: np.ndarray,
    *,
    period_s: float = CONTROL_PERIOD_S,
    model: KinematicModel = IRB2000_KINEMATICS,
    servo: ServoSpec = IDEAL_SERVO,
) -> IKLoop:
    """Close the loop of any IK controller with a :class:`JointIncrementServo` (of the ``servo`` model).

    The controller takes ``joint_positions`` and the desired motion and gives
    ``joint_increments`` (the ports of :class:`DampedLeastSquaresIK`); its
    desired-motion inputs are left for the caller (see :func:`connect_desired_motion`).
    """
    controller = builder.AddSystem(controller)
    servo_system = builder.AddSystem(JointIncrementServo(q0_rad, period_s=period_s, model=model, servo=servo))
    outputs = _controller_outputs(builder, controller)
    builder.Connect(outputs["joint_increments"], servo_system.GetInputPort("joint_increments"))
    builder.Connect(servo_system.GetOutputPort("joint_positions"), controller.GetInputPort("joint_positions"))
    return IKLoop(controller, servo_system, outputs)


def _controller_outputs(builder: DiagramBuilder, controller: LeafSystem) -> dict[str, OutputPort]:
    """The ports of :data:`~irb_drake.loop.CONTROLLER_PIECES` (see :class:`IKLoop`)."""
    names = CONTROLLER_PIECES
    if not (isinstance(controller, IKController) and set(names) <= set(controller.scheme.ports)):
        return {name: controller.GetOutputPort(name) for name in names if controller.HasOutputPort(name)}
    cut, index = controller_cut(controller.GetInputPort("joint_positions").size())
    pieces = builder.AddSystem(Demultiplexer(cut))
    pieces.set_name(f"{controller.get_name()}_pieces")
    builder.Connect(controller.GetOutputPort("telemetry"), pieces.get_input_port())
    return {name: pieces.get_output_port(index[name]) for name in names}


def add_dls_ik_loop(
    builder: DiagramBuilder,
    params: IKParameters,
    q0_rad: np.ndarray,
    *,
    period_s: float = CONTROL_PERIOD_S,
    model: KinematicModel = IRB2000_KINEMATICS,
    servo: ServoSpec = IDEAL_SERVO,
) -> IKLoop:
    """Add a :class:`DampedLeastSquaresIK` and a :class:`JointIncrementServo` in closed loop."""
    controller = DampedLeastSquaresIK(params, period_s=period_s, model=model)
    return add_ik_loop(builder, controller, q0_rad, period_s=period_s, model=model, servo=servo)


def connect_desired_motion(builder: DiagramBuilder, source: LeafSystem, controller: LeafSystem) -> None:
    """Connect a source's desired position, orientation and velocity to a controller.

    A :class:`CartesianTrajectorySource` gives the position and velocity through a C++ ``Demultiplexer`` of its
    ``telemetry`` (``<source>_pieces``): one call into Python per period instead of one per port.
    """
    outputs = {name: source.GetOutputPort(name) for name in DESIRED_MOTION_PORTS}
    if isinstance(source, CartesianTrajectorySource):
        slices = telemetry.source_slices()
        pieces = builder.AddSystem(Demultiplexer([part.stop - part.start for part in slices.values()]))
        pieces.set_name(f"{source.get_name()}_pieces")
        builder.Connect(source.GetOutputPort("telemetry"), pieces.get_input_port())
        for i, name in enumerate(slices):
            outputs[name] = pieces.get_output_port(i)
    for name, port in outputs.items():
        builder.Connect(port, controller.GetInputPort(name))


def add_loggers(
    builder: DiagramBuilder,
    systems: dict[str, LeafSystem],
    signals: dict[str, tuple[str, str]],
    period_s: float = CONTROL_PERIOD_S,
) -> dict[str, VectorLogSink]:
    """One ``VectorLogSink`` per signal (name -> (system key, output port)), named ``log_<name>``."""
    loggers = {}
    for name, (system_key, port_name) in signals.items():
        logger = LogVectorOutput(systems[system_key].GetOutputPort(port_name), builder, period_s)
        logger.set_name(f"log_{name}")
        loggers[name] = logger
    return loggers


def collect_logs(loggers: dict[str, VectorLogSink], root_context) -> dict[str, np.ndarray]:
    """``{"t": sample times, name: data, ...}`` of the loggers in a simulated diagram.

    Each signal's first axis is the sample; see :func:`log_array` for its shape and type.
    """
    logs: dict[str, np.ndarray] = {}
    for name, logger in loggers.items():
        log = logger.FindLog(root_context)
        logs.setdefault("t", log.sample_times().copy())
        logs[name] = log_array(name, log.data().T)
    return logs


def add_singular_value_monitor(
    builder: DiagramBuilder, loop: IKLoop, model: KinematicModel = IRB2000_KINEMATICS
) -> SingularValueMonitor:
    """Add a :class:`SingularValueMonitor` watching the loop's joints and weighting
    (``loop.controller_outputs``)."""
    monitor = builder.AddSystem(SingularValueMonitor(model))
    builder.Connect(loop.servo.GetOutputPort("joint_positions"), monitor.GetInputPort("joint_positions"))
    for name in ("wrist_weight", "weighting_direction"):
        builder.Connect(loop.controller_outputs[name], monitor.GetInputPort(name))
    return monitor


def add_telemetry_logger(
    builder: DiagramBuilder, systems: dict[str, LeafSystem], period_s: float = CONTROL_PERIOD_S
) -> dict[str, VectorLogSink]:
    """One ``VectorLogSink``, ``log_telemetry``, of the systems' ``telemetry`` ports stacked in the order of
    :data:`TELEMETRY_PORTS`."""
    stack = builder.AddSystem(Multiplexer(list(port_sizes(systems).values())))
    stack.set_name("telemetry")
    for i, (key, port) in enumerate(TELEMETRY_PORTS.items()):
        builder.Connect(systems[key].GetOutputPort(port), stack.get_input_port(i))
    logger = LogVectorOutput(stack.get_output_port(), builder, period_s)
    logger.set_name("log_telemetry")
    return {"telemetry": logger}


@dataclass
class CaseDiagram:
    """The built Diagram and handles to its systems and loggers."""

    case: Case
    diagram: Diagram
    source: CartesianTrajectorySource
    controller: DampedLeastSquaresIK
    servo: JointIncrementServo
    loggers: dict[str, VectorLogSink]
    period_s: float
    model: KinematicModel
    visualizer: object | None = None

    def systems(self) -> dict[str, LeafSystem]:
        """The systems keyed as :data:`TELEMETRY_PORTS`."""
        return {"source": self.source, "controller": self.controller, "servo": self.servo}

    def collect_logs(self, root_context) -> dict[str, np.ndarray]:
        """``{"t": sample times, signal: data, ...}``, every signal of ``LOGGED_SIGNALS``, from the telemetry."""
        log = self.loggers["telemetry"].FindLog(root_context)
        n = self.servo.GetOutputPort("joint_positions").size()
        pieces = telemetry.split(log.data().T, port_sizes(self.systems()))
        signals = diagram_signals(pieces, n, self.period_s, self.model)
        return {"t": log.sample_times().copy(), **signals}


def add_case_trajectory_and_loop(
    builder: DiagramBuilder,
    case: Case,
    controller: LeafSystem,
    *,
    period_s: float = CONTROL_PERIOD_S,
    model: KinematicModel = IRB2000_KINEMATICS,
) -> tuple[CartesianTrajectorySource, IKLoop]:
    """The case's trajectory source driving ``controller`` in closed loop with the servo."""
    q0 = np.array(case.q0)
    p0, R0, _ = model.pose_and_jacobian(q0)
    source = builder.AddSystem(CartesianTrajectorySource(p0, R0, case.dp, case.duration, case.blend))
    loop = add_ik_loop(builder, controller, q0, period_s=period_s, model=model, servo=case.servo)
    connect_desired_motion(builder, source, loop.controller)
    return source, loop


def build_case_diagram(
    case: Case,
    *,
    period_s: float = CONTROL_PERIOD_S,
    log: bool = True,
    visualize: Callable[[DiagramBuilder, OutputPort], object] | None = None,
    model: KinematicModel = IRB2000_KINEMATICS,
) -> CaseDiagram:
    """Build the named Diagram that simulates ``case`` at the control period.

    ``log=False`` leaves out the loggers (for drawing the control loop alone);
    ``visualize(builder, joint_positions_port)`` may add a visualizer, which is
    returned as ``CaseDiagram.visualizer``.
    """
    builder = DiagramBuilder()
    controller = DampedLeastSquaresIK(case.ik, period_s=period_s, model=model)
    source, loop = add_case_trajectory_and_loop(builder, case, controller, period_s=period_s, model=model)
    systems = {"source": source, "controller": loop.controller, "servo": loop.servo}
    loggers = add_telemetry_logger(builder, systems, period_s) if log else {}
    visualizer = visualize(builder, loop.servo.GetOutputPort("joint_positions")) if visualize else None
    diagram = builder.Build()
    diagram.set_name(f"{model.name}_{case.ik.scheme}_ik")
    return CaseDiagram(case, diagram, source, loop.controller, loop.servo, loggers, period_s, model, visualizer)
