"""``irb-drake animate``: replay a case in Meshcat and save it as a self-contained HTML page.

The case's Diagram runs with a MeshcatVisualizer attached and recording.  To
the recording are added, from the logs: the end-effector trace (dots that
appear as the tool passes) and a marker on the tool whose colour follows the
true sigma6 / epsilon (see :func:`irb_drake.visualization.singularity_colour`);
the desired path is drawn as a line.  ``Meshcat.StaticHtml()`` then gives one
HTML file that plays the animation offline.
"""

from __future__ import annotations

import html
from dataclasses import dataclass
from pathlib import Path

from pydrake.geometry import Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform

from .cases import Case
from .diagram import build_case_diagram
from .kinematics import kinematics
from .outputs import text_writer, write_file
from .simulation import CaseResult, simulate, step_count, summarize
from .visualization import MARKER_RADIUS_M, add_robot_visualizer, singularity_colour, start_meshcat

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
        f"final error {s['final_translation_error_m']:.4f} m, {s['final_orientation_error_rad']:.4f} rad<br>"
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


def animate_case(case: Case, meshcat: Meshcat | None = None) -> Animation:
    """Simulate ``case`` with the robot drawn in Meshcat; return the logs and the static HTML.

    Without ``meshcat`` a server on the loopback address is started for the recording and
    stopped when this returns (the page is self-contained).
    """
    meshcat = meshcat or start_meshcat()
    built = build_case_diagram(case, visualize=lambda builder, q: add_robot_visualizer(builder, q, meshcat))
    visualizer = built.visualizer
    visualizer.StartRecording(set_transforms_while_recording=True)
    logs = simulate(built, step_count(case.duration, built.period_s))
    visualizer.StopRecording()
    result = CaseResult(case, logs, summarize(case, logs, period_s=built.period_s), 0.0)

    animation = visualizer.get_mutable_recording()
    animation.set_loop_mode(animation.LoopMode.kLoopOnce)
    animation.set_clamp_when_finished(True)
    p_tool = kinematics(logs["q"]).p_m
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
