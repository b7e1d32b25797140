"""The drawn Diagram, the Meshcat animation, and the teleoperation Diagram."""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import ConstantVectorSource

from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.io.outputs import write_tree
from irb_drake.io.parameters import IKParameters
from irb_drake.model.kinematics import jacobian, kinematics, shoulder_singularity_function
from irb_drake.model.robot import IRB2000
from irb_drake.motion.twist_integration import limit_lead, rotation_from_vector, rotation_to_vector
from irb_drake.sim.builders import controller_cut
from irb_drake.systems.meshcat_teleop import TWIST_SLIDERS
from irb_drake.viz.drawing import DIAGRAMS, DIAGRAMS_DIR, diagram_writers, graphviz_dot
from irb_drake.viz.meshcat_robot import start_meshcat
from irb_drake.viz.replay import DESIRED, MARKER, animate_case, write_animation
from irb_drake.viz.teleop import DEFAULT_Q0, build_teleop_diagram, teleop_logs
from tests.conftest import free_port


@pytest.fixture(scope="module")
def meshcat():
    return start_meshcat()  # loopback only


@pytest.mark.parametrize(("stem", "with_loggers"), list(DIAGRAMS.items()))
def test_committed_dot_files_match_the_built_diagram(stem, with_loggers):
    assert (DIAGRAMS_DIR / f"{stem}.dot").read_text() == graphviz_dot(with_loggers), "run: irb-drake diagram"


def test_drawing_names_systems_ports_and_the_feedback_loop():
    dot = graphviz_dot(with_loggers=False)
    names = ("cartesian_trajectory", "cartesian_trajectory_pieces", "dls_ik", "joint_servo", "dls_ik_pieces")
    for name in names:
        assert f"name={name}" in dot
    for port in ("joint_positions", "joint_increments", "desired_velocity", "wrist_weight", "telemetry"):
        assert f">{port}</TD>" in dot
    # the servo's joint_positions (s3:y0) feeds back to the controller's first input (s2:u0); the controller's
    # telemetry (its last port, s2:y12) goes to the C++ Demultiplexer (s4), whose piece of the increments drives
    # the servo (s3:u0)
    piece = controller_cut(6)[1]["joint_increments"]
    assert "s3:y0:e -> s2:u0:w" in dot and "s2:y12:e -> s4:u0:w" in dot and f"s4:y{piece}:e -> s3:u0:w" in dot
    logged = graphviz_dot(with_loggers=True)
    assert logged.count("VectorLogSink") == 1 and "name=log_telemetry" in logged
    assert "SingularValueMonitor" not in logged and "name=telemetry" in logged  # its signals: after the run


def test_every_demultiplexer_output_is_labelled_by_the_input_it_feeds():
    """In the control loop, each output of a Demultiplexer that feeds a port is labelled with that port's name
    (Drake draws ``y0``, ``y1``...); the pieces nothing reads say so.  Fails before the fix: ``y0`` ... ``y5``."""
    dot = graphviz_dot(with_loggers=False)
    nodes = dict(re.findall(r"^(s\d+) \[shape=none.*?label=<(.*?)>\];", dot, flags=re.S | re.M))
    demultiplexers = [node for node, text in nodes.items() if "<B>Demultiplexer</B>" in text]
    assert len(demultiplexers) == 2

    def port_label(node: str, port: str) -> str:
        return re.search(rf'<TD PORT="{port}" [^>]*>([^<]*)</TD>', nodes[node]).group(1)

    fed = 0
    for node in demultiplexers:
        outputs = re.findall(r'<TD PORT="(y\d+)"', nodes[node])
        for out in outputs:
            targets = re.findall(rf"^{node}:{out}:e -> (s\d+):(u\d+):w$", dot, flags=re.M)
            label = port_label(node, out)
            if targets:
                fed += 1
                assert {port_label(n, u) for n, u in targets} == {label}, (node, out)
            else:
                assert label == "(not used)" or not label.startswith("y"), (node, out, label)
    assert fed >= 3  # the desired position and velocity, the increments


def test_write_diagrams_with_and_without_graphviz(tmp_path, monkeypatch):
    writers, hint = diagram_writers()
    write_tree(tmp_path / "with", writers)
    if hint is None:
        assert (tmp_path / "with" / "irb2000_case_study.svg").read_text().lstrip().startswith("<?xml")
    monkeypatch.setenv("PATH", "")
    writers, hint = diagram_writers()
    files = write_tree(tmp_path / "without", writers)
    assert sorted(f.name for f in files) == ["irb2000_case_study.dot", "irb2000_control_loop.dot"]
    assert "apt-get install graphviz" in hint


def test_animation_is_a_self_contained_page_with_robot_path_and_marker(tmp_path, meshcat):
    case = BUILTIN_CASES["traj1-dls"].replace(duration=0.5, blend=0.1)
    animation = animate_case(case, meshcat)
    out = write_animation(animation, tmp_path / "a.html")
    page = out.read_text()
    assert page.startswith("<!DOCTYPE html>") or page.lstrip().lower().startswith("<html")
    assert "irb-drake-legend" in page and "traj1-dls" in page
    assert not re.search(r"<script[^>]+src=\"https?://", page)  # no scripts fetched from the network
    assert meshcat.HasPath(DESIRED) and meshcat.HasPath(MARKER)
    assert meshcat.HasPath("/drake/visualizer/irb2000/link_6")
    assert animation.result.summary.steps == 42


def test_velocity_source_leash_and_rotation_helpers(rng):
    for _ in range(20):
        phi = rng.normal(size=3)
        phi *= rng.uniform(0, 3) / np.linalg.norm(phi)
        np.testing.assert_allclose(rotation_to_vector(rotation_from_vector(phi)), phi, atol=1e-10)
    R = rotation_from_vector([0.1, 0.2, 0.3])
    p_d, R_d, pulled = limit_lead([1.0, 0, 0], rotation_from_vector([0, 0, 0.3]) @ R, [0.0, 0, 0], R, 0.02, 0.05)
    assert pulled
    np.testing.assert_allclose(p_d, [0.02, 0, 0])
    np.testing.assert_allclose(np.linalg.norm(rotation_to_vector(R_d @ R.T)), 0.05)


def twist_towards(direction, speed_m_s):
    d = np.asarray(direction, dtype=float)
    return np.concatenate([speed_m_s * d / np.linalg.norm(d), np.zeros(3)])


def drive(params, q0, twist, seconds):
    built = build_teleop_diagram(params, q0, command=ConstantVectorSource(twist), log=True)
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    simulator.AdvanceTo(seconds + 0.006)
    return teleop_logs(built, simulator)


def assert_safe(logs):
    for name in ("q", "qdot", "qdot_command", "sigma_estimates", "damping"):
        assert np.isfinite(logs[name]).all(), name
    assert (np.abs(logs["qdot"]) <= IRB2000.speed_limits * (1 + 1e-12)).all()
    assert (logs["q"] >= IRB2000.lower_limits - 1e-12).all() and (logs["q"] <= IRB2000.upper_limits + 1e-12).all()


@pytest.mark.parametrize("scheme", ["dls", "wdls"])
def test_headless_joystick_through_the_wrist_singularity(scheme):
    twist = twist_towards([0.18, 0.45, -0.45], 0.3)  # Trajectory 1's direction, held for 2 s
    logs = drive(IKParameters(scheme=scheme), DEFAULT_Q0, twist, 2.0)
    assert_safe(logs)
    assert logs["singular_values"][:, 5].min() < 0.005  # it really went through the singularity
    assert (logs["damping"] > 0.03).any()  # ... and was damped there
    # outside the singular region (no damping, no limiting) the arm moves exactly as commanded
    q, qdot = logs["q"][:-1], logs["qdot"][:-1]
    free = (logs["damping"][:-1] == 0) & (np.abs(qdot) < 0.999 * IRB2000.speed_limits).all(axis=1)
    assert free.sum() > 50
    v = np.einsum("nij,nj->ni", jacobian(q[free]), qdot[free])
    np.testing.assert_allclose(v, np.broadcast_to(twist, v.shape), atol=1e-9)
    moved = kinematics(logs["q"][-1]).p_m - kinematics(logs["q"][0]).p_m
    assert np.dot(moved, twist[:3]) / np.linalg.norm(twist[:3]) > 0.5  # more than 0.5 of the 0.6 m commanded


def test_headless_joystick_through_the_shoulder_singularity():
    q0 = np.array(BUILTIN_CASES["traj2-a"].q0)  # wrist centre 6 mm from the joint 1 axis, wrist near q5 = 0
    logs = drive(IKParameters(scheme="dls", feedback_gain=12.0), q0, twist_towards([-1, -1, 0], 0.1), 1.0)
    assert_safe(logs)
    reach = shoulder_singularity_function(logs["q"])
    assert reach.min() < 0 < reach.max()  # the wrist centre crossed the joint 1 axis
    assert logs["singular_values"][:, 5].min() < 0.002
    assert logs["damping"].max() > 0.03


def test_sliders_drive_the_arm(meshcat):
    built = build_teleop_diagram(IKParameters(scheme="wdls"), DEFAULT_Q0, meshcat=meshcat, log=True)
    meshcat.SetSliderValue(TWIST_SLIDERS[2][0], -0.2)  # vz = -0.2 m/s
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.5)
    logs = teleop_logs(built, simulator)
    moved = kinematics(logs["q"][-1]).p_m - kinematics(logs["q"][0]).p_m
    np.testing.assert_allclose(moved, [0, 0, -0.2 * logs["t"][-1]], atol=2e-3)
    values = built.status.values(built.status.GetMyContextFromRoot(simulator.get_context()))
    assert 0 < values["sigma6 estimate"] < values["sigma5 estimate"]
    meshcat.SetSliderValue(TWIST_SLIDERS[2][0], 0.0)


def test_teleop_command_line_runs_and_rejects_bad_options():
    port = free_port()
    ok = subprocess.run(
        [sys.executable, "-m", "irb_drake.cli", "teleop", "--duration", "0.2", "--port", str(port)],
        capture_output=True,
        text=True,
    )
    assert ok.returncode == 0, ok.stderr
    assert f"http://127.0.0.1:{port}" in ok.stdout and "stopped at t = 0.2 s" in ok.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "irb_drake.cli", "teleop", "--w-min", "3"], capture_output=True, text=True
    )
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines()[-1] == "error: --w-min: must be <= 1, got 3"
