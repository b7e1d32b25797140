"""``irb-drake teleop``: drive the arm with end-effector velocity commands, live in Meshcat.

The paper's motivating use (Section I): an operator leads the arm through a
singularity with joystick-style commands and no warning.  The Diagram is the
case study's controller and servo, with the trajectory source replaced by a
:class:`~irb_drake.systems.cartesian_velocity_source.CartesianVelocitySource`:

.. code-block:: text

    velocity command ──> velocity_command_source ──desired motion──> dls_ik ──> joint_servo ─┐
    (sliders or any        ^                                          ^                      │
     6-vector source)      └──────────────── joint_positions ─────────┴──────────────────────┘
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import VectorLogSink

from irb_drake.io.cases import TRAJECTORY1_Q0_RAD
from irb_drake.io.parameters import IKParameters
from irb_drake.io.servers import DEFAULT_MESHCAT_HOST, DEFAULT_MESHCAT_PORT
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.sim.builders import (
    IKLoop,
    add_dls_ik_loop,
    add_loggers,
    add_singular_value_monitor,
    collect_logs,
    connect_desired_motion,
)
from irb_drake.systems.cartesian_velocity_source import CartesianVelocitySource
from irb_drake.systems.meshcat_teleop import QUIT_BUTTON, MeshcatStatusDisplay, MeshcatTwistSliders
from irb_drake.viz.meshcat_robot import add_robot_visualizer, start_meshcat

#: The default start: Trajectory 1's.
DEFAULT_Q0 = TRAJECTORY1_Q0_RAD

#: Logged signals of a teleop run: log name -> (system key, output port).
TELEOP_LOGS = {
    "q": ("servo", "joint_positions"),
    "qdot": ("servo", "joint_velocities"),
    "qdot_command": ("controller", "joint_velocity_command"),
    "velocity_command": ("source", "desired_velocity"),
    "p_desired": ("source", "desired_position"),
    "sigma_estimates": ("controller", "singular_value_estimates"),
    "singular_values": ("monitor", "singular_values"),
    "damping": ("controller", "damping"),
    "translation_error": ("controller", "translation_error"),
    "orientation_error": ("controller", "orientation_error"),
    "estimate_crossing": ("controller", "estimate_crossing"),
    "damping_fallback": ("controller", "damping_fallback"),
    "fault": ("controller", "fault"),
    "leash_active": ("source", "leash_active"),
}


@dataclass
class TeleopDiagram:
    diagram: Diagram
    source: CartesianVelocitySource
    loop: IKLoop
    loggers: dict[str, VectorLogSink]
    status: MeshcatStatusDisplay | None


def build_teleop_diagram(
    params: IKParameters,
    q0_rad: np.ndarray = DEFAULT_Q0,
    *,
    meshcat: Meshcat | None = None,
    command: LeafSystem | None = None,
    log: bool = False,
    period_s: float = CONTROL_PERIOD_S,
    model: KinematicModel = IRB2000_KINEMATICS,
) -> TeleopDiagram:
    """Teleoperation Diagram: velocity commands from ``command`` (default: Meshcat sliders).

    ``command`` is any system whose first output is the 6-vector twist
    [m/s; rad/s]; if it has a ``joint_positions`` input, the measured joint
    angles are connected to it.  With ``meshcat`` the robot and the controller's status are
    drawn; with ``log`` the signals of :data:`TELEOP_LOGS` are logged.  ``model`` is the arm (default: the IRb 2000).
    """
    if command is None and meshcat is None:
        raise ValueError("teleop needs a command source or a Meshcat for its sliders")
    builder = DiagramBuilder()
    command = builder.AddSystem(command if command is not None else MeshcatTwistSliders(meshcat))
    source = builder.AddSystem(CartesianVelocitySource(period_s=period_s, model=model))
    loop = add_dls_ik_loop(builder, params, q0_rad, period_s=period_s, model=model)
    builder.Connect(command.get_output_port(0), source.GetInputPort("velocity_command"))
    if command.HasInputPort("joint_positions"):  # a command that looks at the arm (e.g. the soak's)
        builder.Connect(loop.servo.GetOutputPort("joint_positions"), command.GetInputPort("joint_positions"))
    builder.Connect(loop.servo.GetOutputPort("joint_positions"), source.GetInputPort("joint_positions"))
    connect_desired_motion(builder, source, loop.controller)
    status = None
    if meshcat is not None:
        q = loop.servo.GetOutputPort("joint_positions")
        add_robot_visualizer(builder, q, meshcat, publish_period_s=0.04, model=model)
        status = builder.AddSystem(MeshcatStatusDisplay(meshcat, params.epsilon, model=model))
        for name in ("singular_value_estimates", "damping", "wrist_weight"):
            builder.Connect(loop.controller.GetOutputPort(name), status.GetInputPort(name))
        builder.Connect(loop.servo.GetOutputPort("joint_positions"), status.GetInputPort("joint_positions"))
    loggers = {}
    if log:
        systems = {"source": source, "controller": loop.controller, "servo": loop.servo}
        systems["monitor"] = add_singular_value_monitor(builder, loop, model)
        loggers = add_loggers(builder, systems, TELEOP_LOGS, period_s)
    diagram = builder.Build()
    diagram.set_name(f"{model.name}_teleop")
    return TeleopDiagram(diagram, source, loop, loggers, status)


def teleop_logs(built: TeleopDiagram, simulator: Simulator) -> dict[str, np.ndarray]:
    """The logged signals, first axis the sample."""
    return collect_logs(built.loggers, simulator.get_context())


def run_teleop(
    params: IKParameters,
    q0_rad: np.ndarray,
    *,
    duration_s: float | None,
    host: str = DEFAULT_MESHCAT_HOST,
    port: int | None = DEFAULT_MESHCAT_PORT,
    print_fn=print,
    model: KinematicModel = IRB2000_KINEMATICS,
) -> None:
    """Serve the live session on ``host:port`` until Quit is pressed, Ctrl-C, or ``duration_s`` of simulated time."""
    meshcat = start_meshcat(host, port)
    meshcat.AddButton(QUIT_BUTTON)
    built = build_teleop_diagram(params, q0_rad, meshcat=meshcat, model=model)
    simulator = Simulator(built.diagram)
    simulator.set_target_realtime_rate(1.0)
    simulator.Initialize()
    print_fn(f"teleop: open {meshcat.web_url()} and use the sliders in the Controls panel (Quit or Ctrl-C to end)")
    context = simulator.get_context()
    last_print = time.monotonic()
    while duration_s is None or context.get_time() < duration_s:
        if meshcat.GetButtonClicks(QUIT_BUTTON) > 0:
            break
        simulator.AdvanceTo(context.get_time() + 0.1)
        if time.monotonic() - last_print > 1.0 and built.status is not None:
            last_print = time.monotonic()
            values = built.status.values(built.status.GetMyContextFromRoot(context))
            q = built.loop.servo.GetOutputPort("joint_positions").Eval(built.loop.servo.GetMyContextFromRoot(context))
            print_fn(
                f"t = {context.get_time():6.1f} s  "
                + "  ".join(f"{k} {v:.4f}" for k, v in values.items())
                + "  q [rad] = "
                + " ".join(f"{x:+.2f}" for x in q)
            )
    print_fn(f"teleop: stopped at t = {context.get_time():.1f} s")
