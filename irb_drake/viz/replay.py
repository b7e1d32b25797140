"""``irb-drake animate``: replay a case in Meshcat and save it as a self-contained HTML page.

The case runs as usual (:func:`irb_drake.sim.simulation.run_case`); then its logged
joint positions are replayed into a recording MeshcatVisualizer.  To the
recording are added, from the logs: the end-effector trace (dots that appear
as the tool passes) and a marker on the tool whose colour follows the
true sigma6 / epsilon (see :func:`irb_drake.viz.meshcat_robot.singularity_colour`);
the desired path is drawn as a line.  ``Meshcat.StaticHtml()`` then gives one
HTML file that plays the animation offline.
"""

from __future__ import annotations

import html
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from irb_drake.io.cases import Case
from irb_drake.io.outputs import text_writer, write_file
from irb_drake.model.kinematics import KinematicModel
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.sim.simulation import CaseResult, case_model, run_case
from irb_drake.systems.meshcat_teleop import MARKER_RADIUS_M, singularity_colour
from irb_drake.viz.meshcat_robot import add_robot_visualizer, start_meshcat

MARKER = "/case/singularity_marker"
TRACE = "/case/end_effector_trace"
DESIRED = "/case/desired_path"
#: Draw one trace dot every this many control periods.
TRACE_EVERY = 2


@dataclass
class Animation:
    result: CaseResult
    html: str


#: Opening ``FILE.html#t=0.5`` pauses the replay at 0.5 s, as soon as the recording has loaded.
_SEEK_SCRIPT = """<script>
(function () {
  const match = /t=([0-9.]+)/.exec(window.location.hash);
  if (!match) return;
  const poll = setInterval(function () {
    if (typeof viewer === "undefined" || !viewer.animator || !(viewer.animator.duration > 0)) return;
    clearInterval(poll);
    viewer.animator.pause();
    viewer.animator.seek(parseFloat(match[1]));
    viewer.set_dirty();
  }, 20);
})();
</script>
"""


def _legend(case: Case, result: CaseResult) -> str:
    s = result.summary
    text = (
        f"<b>{html.escape(case.name)}</b>: {case.ik.scheme.upper()}, estimator {case.ik.estimator}, "
        f"K = {case.ik.feedback_gain:g}/s<br>"
        f"final error {s.final_translation_error_m:.4f} m, {s.final_orientation_error_rad:.4f} rad<br>"
        "green line: desired path; dots: end-effector trace<br>"
        "tool marker: <span style='color:#e51'>red</span> sigma6 = 0, "
        "<span style='color:#cb0'>yellow</span> sigma6 = epsilon, "
        "<span style='color:#2a2'>green</span> sigma6 &ge; 4 epsilon"
    )
    return (
        "<div id='irb-drake-legend' style='position:absolute;left:10px;top:10px;z-index:10;"
        "font:13px sans-serif;background:rgba(255,255,255,0.8);padding:6px 10px;border-radius:4px'>"
        f"{text}</div>"
    )


def _replay(logs: dict[str, np.ndarray], period_s: float, meshcat: Meshcat, model: KinematicModel):
    """Record the logged joint positions in ``meshcat``; return the visualizer, whose recording holds them.

    The replay Diagram holds Drake's C++ systems only (a zero-order hold of the logged ``q``,
    the plant's geometry and the visualizer), so it and its server go away with the last reference.
    """
    builder = DiagramBuilder()
    q = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(logs["t"], logs["q"].T)))
    q.set_name("logged_joint_positions")
    visualizer = add_robot_visualizer(builder, q.get_output_port(), meshcat, publish_period_s=period_s, model=model)
    simulator = Simulator(builder.Build())
    visualizer.StartRecording(set_transforms_while_recording=True)
    simulator.Initialize()
    simulator.AdvanceTo(float(logs["t"][-1]) + 0.5 * period_s)
    visualizer.StopRecording()
    return visualizer


def animate_case(case: Case, meshcat: Meshcat | None = None) -> Animation:
    """Simulate ``case``, replay its joint positions in Meshcat; return the run and the static HTML.

    Without ``meshcat`` a server on the loopback address is started for the replay; it stops
    when the returned page is all that is left of it.
    """
    result = run_case(case)
    logs = result.logs
    model = case_model(case)
    meshcat = meshcat or start_meshcat()
    visualizer = _replay(logs, CONTROL_PERIOD_S, meshcat, model)

    animation = visualizer.get_mutable_recording()
    animation.set_loop_mode(animation.LoopMode.kLoopOnce)
    animation.set_clamp_when_finished(True)
    p_tool = np.array([model.pose_and_jacobian(q)[0] for q in logs["q"]])
    meshcat.SetLine(DESIRED, logs["p_desired"].T, 3.0, Rgba(0.1, 0.7, 0.2, 1.0))
    meshcat.SetObject(MARKER, Sphere(MARKER_RADIUS_M), Rgba(1, 1, 1, 1))
    eps = case.ik.epsilon
    for k, t in enumerate(logs["t"]):
        frame = animation.frame(float(t))
        animation.SetTransform(frame, MARKER, RigidTransform(p_tool[k]))
        c = singularity_colour(float(logs["singular_values"][k, 5]), eps)
        animation.SetProperty(frame, MARKER + "/<object>", "material.color", [c.r(), c.g(), c.b()])
    for k in range(0, len(p_tool), TRACE_EVERY):
        dot = f"{TRACE}/{k:05d}"
        meshcat.SetObject(dot, Sphere(0.006), Rgba(0.15, 0.3, 0.9, 1.0))
        meshcat.SetTransform(dot, RigidTransform(p_tool[k]))
        animation.SetProperty(0, dot, "visible", k == 0)
        animation.SetProperty(animation.frame(float(logs["t"][k])), dot, "visible", True)
    visualizer.PublishRecording()
    page = meshcat.StaticHtml()
    page = page.replace("<body>", "<body>" + _legend(case, result), 1)
    page = page.replace("</body>", _SEEK_SCRIPT + "</body>", 1)
    return Animation(result, page)


def write_animation(animation: Animation, out_file: Path) -> Path:
    """Write the HTML page, whole or not at all."""
    return write_file(out_file, text_writer(animation.html))
