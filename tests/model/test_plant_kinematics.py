"""Any arm's kinematics through MultibodyPlant: against the IRb 2000's closed form and against Pinocchio.

Pinocchio (PyPI ``pin``) and the robot models of PyPI ``example-robot-data`` are test-only
dependencies: real URDFs that nobody here wrote, read by an independent library.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from irb_drake.errors import InputError
from irb_drake.io.parameters import IKParameters
from irb_drake.model.kinematics import kinematics
from irb_drake.model.plant_kinematics import PlantKinematics
from irb_drake.model.robot import IRB2000
from irb_drake.model.urdf import URDF_PATH
from irb_drake.sim.builders import add_dls_ik_loop, connect_desired_motion
from irb_drake.systems import CartesianTrajectorySource
from tests.arms import PACKAGES, PANDA, ROBOTS, UR5, UR5_SHUFFLED_JOINTS
from tests.conftest import assert_case_file_refused

#: Where example-robot-data installs its models (its cmeel prefix inside site-packages).


def test_the_plant_model_of_the_irb2000_is_its_closed_form(rng):
    model = PlantKinematics(URDF_PATH, "tool0", "base_link")
    assert model.joint_names == tuple(f"joint_{i}" for i in range(1, 7))
    np.testing.assert_array_equal(model.speed_limits_rad_s, IRB2000.speed_limits)
    np.testing.assert_array_equal(model.lower_limits_rad, IRB2000.lower_limits)
    for q in rng.uniform(IRB2000.lower_limits, IRB2000.upper_limits, size=(200, 6)):
        p, R, J = model.pose_and_jacobian(q)
        k = kinematics(q)
        np.testing.assert_allclose(p, k.p_m, atol=1e-12)
        np.testing.assert_allclose(R, k.R, atol=1e-12)
        np.testing.assert_allclose(J, k.J, atol=1e-12)


def pinocchio_pose_and_jacobian(urdf: Path, frame: str, q_all: np.ndarray, columns: list[int]):
    robot = pinocchio.buildModelFromUrdf(str(urdf))
    data = robot.createData()
    pinocchio.forwardKinematics(robot, data, q_all)
    pinocchio.updateFramePlacements(robot, data)
    frame_id = robot.getFrameId(frame)
    J = pinocchio.computeFrameJacobian(robot, data, q_all, frame_id, pinocchio.LOCAL_WORLD_ALIGNED)
    X = data.oMf[frame_id]
    return X.translation, X.rotation, J[:, columns]  # Pinocchio's motion vectors are [linear; angular] too


@pytest.mark.parametrize(
    ("urdf", "frame", "base", "joints"),
    [
        (UR5, "tool0", "base_link", None),
        (PANDA, "panda_hand", "panda_link0", [f"panda_joint{i}" for i in range(1, 8)]),
    ],
    ids=["ur5", "panda"],
)
def test_real_robots_agree_with_pinocchio(rng, urdf, frame, base, joints):
    model = PlantKinematics(urdf, frame, base, joints=joints, packages=PACKAGES)
    n = model.num_joints
    assert n == (6 if joints is None else 7)
    robot = pinocchio.buildModelFromUrdf(str(urdf))
    names = list(robot.names)[1:]  # the universe first
    index = {name: robot.joints[i + 1].idx_q for i, name in enumerate(names)}
    columns = [robot.joints[names.index(name) + 1].idx_v for name in model.joint_names]
    lower = np.maximum(model.lower_limits_rad, -np.pi)
    upper = np.minimum(model.upper_limits_rad, np.pi)
    for q in rng.uniform(lower, upper, size=(50, n)):
        q_all = pinocchio.neutral(robot)
        for name, value in zip(model.joint_names, q, strict=True):
            q_all[index[name]] = value
        p, R, J = model.pose_and_jacobian(q)
        p_ref, R_ref, J_ref = pinocchio_pose_and_jacobian(urdf, frame, q_all, columns)
        np.testing.assert_allclose(p, p_ref, atol=1e-12)
        np.testing.assert_allclose(R, R_ref, atol=1e-12)
        np.testing.assert_allclose(J, J_ref, atol=1e-12)


@pytest.mark.parametrize(
    ("urdf", "frame", "base", "joints"),
    [
        (URDF_PATH, "tool0", "base_link", None),
        (UR5, "tool0", "base_link", None),
        (PANDA, "panda_hand", "panda_link0", [f"panda_joint{i}" for i in range(1, 8)]),
    ],
    ids=["irb2000", "ur5", "panda"],
)
def test_the_compiled_serial_chain_is_multibody_plants_kinematics(rng, urdf, frame, base, joints):
    """The chain read once from the plant gives the plant's own pose and Jacobian (Drake's CalcRelativeTransform
    and CalcJacobianSpatialVelocity, at 200 configurations) to 1e-12."""
    model = PlantKinematics(urdf, frame, base, joints=joints, packages=PACKAGES)
    assert model.kinematics_source == "compiled serial chain"
    lower = np.maximum(model.lower_limits_rad, -np.pi)
    upper = np.minimum(model.upper_limits_rad, np.pi)
    for q in rng.uniform(lower, upper, size=(200, model.num_joints)):
        for ours, plants in zip(model.pose_and_jacobian(q), model._plant_pose_and_jacobian(q), strict=True):
            np.testing.assert_allclose(ours, plants, rtol=0, atol=1e-12)


def test_joints_that_are_not_one_chain_in_order_fall_back_to_the_plant_and_say_why(rng):
    joints = list(UR5_SHUFFLED_JOINTS)
    model = PlantKinematics(UR5, "tool0", "base_link", joints=joints, packages=PACKAGES)
    assert model.kinematics_source == (
        "MultibodyPlant: the controlled joints are not one serial chain to the end effector"
    )
    reference = PlantKinematics(UR5, "tool0", "base_link", packages=PACKAGES)  # the chain, in model order
    q = rng.uniform(-np.pi, np.pi, size=6)
    p, R, J = model.pose_and_jacobian(q)
    p_ref, R_ref, J_ref = reference.pose_and_jacobian(q[[1, 0, 2, 3, 4, 5]])
    np.testing.assert_allclose(p, p_ref, atol=1e-12)
    np.testing.assert_allclose(R, R_ref, atol=1e-12)
    np.testing.assert_allclose(J, J_ref[:, [1, 0, 2, 3, 4, 5]], atol=1e-12)


def test_the_ur5_tracks_a_line_under_the_dls_controller():
    """The paper's controller in a Drake diagram, for an arm that is not the IRb 2000."""
    model = PlantKinematics(UR5, "tool0", "base_link", packages=PACKAGES)
    q0 = np.array([0.0, -1.2, 1.6, -1.9, -1.57, 0.0])
    p0, R0, _ = model.pose_and_jacobian(q0)
    builder = DiagramBuilder()
    source = builder.AddSystem(CartesianTrajectorySource(p0, R0, [0.1, -0.1, 0.05], 1.0, 0.2))
    loop = add_dls_ik_loop(builder, IKParameters(feedback_gain=12.0), q0, model=model)
    connect_desired_motion(builder, source, loop.controller)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(1.5)
    context = simulator.get_context()
    q = loop.servo.GetOutputPort("joint_positions").Eval(loop.servo.GetMyContextFromRoot(context))
    p, R, _ = model.pose_and_jacobian(q)
    np.testing.assert_allclose(p, p0 + np.array([0.1, -0.1, 0.05]), atol=1e-3)
    np.testing.assert_allclose(R, R0, atol=1e-3)
    velocities = loop.servo.GetOutputPort("joint_velocities").Eval(loop.servo.GetMyContextFromRoot(context))
    assert (np.abs(velocities) <= model.speed_limits_rad_s * (1 + 1e-12)).all()


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"model_file": "missing.urdf"}, "robot.model"),
        ({"end_effector_frame": "no_such_frame"}, "robot.end_effector_frame"),
        ({"joints": ["shoulder_pan_joint", "nope"]}, "robot.joints"),
        ({"joints": ["shoulder_pan_joint", "shoulder_lift_joint"]}, "robot.joints"),
        ({"speed_limits_rad_s": [3.0] * 5}, "robot.speed_limits_rad_s"),
        ({"speed_limits_rad_s": [3.0] * 5 + [float("inf")]}, "robot.speed_limits_rad_s"),
        ({"wrist_joints": ["wrist_1_joint"]}, "robot.wrist_joints"),
    ],
)
def test_bad_robot_input_is_one_line(changes, field):
    arguments = {"model_file": UR5, "end_effector_frame": "tool0", "base_frame": "base_link", "packages": PACKAGES}
    arguments.update(changes)
    with pytest.raises(InputError) as err:
        PlantKinematics(**arguments)
    assert err.value.field == field and "\n" not in str(err.value)


def ur5_case_text(**robot) -> str:
    table = {"model": str(UR5), "end_effector_frame": "tool0", "base_frame": "base_link", **robot}
    lines = [f"{k} = {json.dumps(v)}" for k, v in table.items()]
    return (
        'name = "ur5"\nq0 = [0.0, -1.2, 1.6, -1.9, -1.57, 0.0]\ndp = [0.05, 0.0, 0.0]\nduration = 0.5\nblend = 0.1\n'
        '[ik]\nscheme = "dls"\n[robot]\n' + "\n".join(lines) + f'\n[robot.packages]\nexample-robot-data = "{ROBOTS}"\n'
    )


@pytest.mark.parametrize(
    ("robot", "q0", "message"),
    [
        ({"model": "missing.urdf"}, None, "error: robot.model: no such file: "),
        ({"end_effector_frame": "nope"}, None, "error: robot.end_effector_frame: no frame 'nope'"),
        ({"joints": ["shoulder_pan_joint", "nope"]}, None, "error: robot.joints: no joint 'nope'"),
        ({"speed_limits_rad_s": [3.0, 3.0]}, None, "error: robot.speed_limits_rad_s: must have 6 elements, got 2"),
        ({}, "[0.0, -1.2, 1.6, -1.9, -1.57]", "error: q0: must have 6 elements, got 5"),
        ({}, "[0.0, -1.2, 4.0, -1.9, -1.57, 0.0]", "error: q0: joint 3 is 4 rad, outside its range"),
    ],
)
def test_bad_robot_cases_are_one_line_from_the_command_line(tmp_path, capsys, robot, q0, message):
    text = ur5_case_text(**robot)
    if q0 is not None:
        text = text.replace("q0 = [0.0, -1.2, 1.6, -1.9, -1.57, 0.0]", f"q0 = {q0}")
    assert_case_file_refused(tmp_path, capsys, text, message)


def test_a_robot_case_round_trips_and_relative_paths_follow_the_case_file(tmp_path):
    from irb_drake.io.cases import case_from_dict, load_case_file

    path = tmp_path / "ur5.toml"
    path.write_text(ur5_case_text(wrist_joints=["wrist_1_joint", "wrist_2_joint"]))
    case = load_case_file(path)
    assert case.robot.model == UR5 and case.robot.wrist_joints == ("wrist_1_joint", "wrist_2_joint")
    assert case_from_dict(case.to_dict()) == case
    relative = tmp_path / "relative.toml"
    relative.write_text(ur5_case_text().replace(f'model = "{UR5}"', 'model = "arms/ur5.urdf"'))
    assert load_case_file(relative).robot.model == tmp_path / "arms" / "ur5.urdf"


def test_animate_replays_a_robot_case_with_its_own_geometry(tmp_path, capsys):
    from irb_drake.cli import main
    from irb_drake.io.cases import load_case_file
    from irb_drake.viz.meshcat_robot import start_meshcat
    from irb_drake.viz.replay import MARKER, animate_case

    path = tmp_path / "ur5.toml"
    path.write_text(ur5_case_text())
    meshcat = start_meshcat()  # loopback only
    animation = animate_case(load_case_file(path), meshcat)
    for link in ("shoulder_link", "forearm_link", "wrist_3_link"):  # the UR5's own bodies
        assert meshcat.HasPath(f"/drake/visualizer/ur5/{link}")
    assert meshcat.HasPath(MARKER) and animation.result.summary.joint_names[0] == "shoulder_pan_joint"
    assert main(["animate", str(path), "--out", str(tmp_path / "a.html")]) == 0
    assert (tmp_path / "a.html").read_text().startswith("<!DOCTYPE html>")
    assert "ur5 replayed in Meshcat (42 steps)" in capsys.readouterr().out


def test_teleop_drives_another_arm_along_the_commanded_twist():
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import ConstantVectorSource

    from irb_drake.viz.teleop import build_teleop_diagram, teleop_logs

    model = PlantKinematics(UR5, "tool0", "base_link", packages=PACKAGES)
    q0 = np.array([0.0, -1.2, 1.6, -1.9, -1.2, 0.0])
    twist = np.array([0.0, 0.1, 0.0, 0.0, 0.0, 0.0])  # 0.1 m/s along y of the base
    built = build_teleop_diagram(
        IKParameters(feedback_gain=12.0), q0, command=ConstantVectorSource(twist), log=True, model=model
    )
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    simulator.AdvanceTo(1.0 + 0.006)
    logs = teleop_logs(built, simulator)
    p0, R0, _ = model.pose_and_jacobian(q0)
    p, R, _ = model.pose_and_jacobian(logs["q"][-1])
    robot = pinocchio.buildModelFromUrdf(str(UR5))  # the motion checked with an independent library
    data = robot.createData()
    pinocchio.forwardKinematics(robot, data, logs["q"][-1])
    pinocchio.updateFramePlacements(robot, data)
    np.testing.assert_allclose(data.oMf[robot.getFrameId("tool0")].translation, p, atol=1e-10)
    np.testing.assert_allclose(p - p0, [0.0, 0.1, 0.0], atol=2e-3)  # the leash lags the command by a few mm
    np.testing.assert_allclose(R, R0, atol=1e-3)
    assert (np.abs(logs["qdot"]) <= model.speed_limits_rad_s * (1 + 1e-12)).all()


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--model", "arm.urdf"], "error: --frame: --model and --frame go together"),
        (["--model", "missing.urdf", "--frame", "tool0"], "error: --model: no such file: 'missing.urdf'"),
        (["--model", str(UR5), "--frame", "tool0", "--package", "nonsense"], "error: --package: must be NAME=FOLDER"),
        (
            ["--model", str(UR5), "--frame", "nope", "--package", f"example-robot-data={ROBOTS}"],
            "error: --frame: no frame 'nope'",
        ),
        (
            ["--model", str(UR5), "--frame", "tool0", "--package", f"example-robot-data={ROBOTS}", "--q0", "0", "0"],
            "error: --q0: must have 6 elements, got 2",
        ),
    ],
)
def test_bad_teleop_arms_are_one_line(capsys, arguments, message):
    from irb_drake.cli import main

    assert main(["teleop", *arguments, "--duration", "0.1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1


def test_the_ranges_can_be_overridden_and_the_controller_keeps_them(tmp_path):
    import json

    from irb_drake.cli import main

    ranges = [[-0.05, 0.05], [-2.0, 0.0], [0.0, 3.0], [-3.0, 0.0], [-3.0, 0.0], [-1.0, 1.0]]
    model = PlantKinematics(UR5, "tool0", "base_link", packages=PACKAGES, position_limits_rad=ranges)
    np.testing.assert_array_equal(model.lower_limits_rad, [r[0] for r in ranges])
    np.testing.assert_array_equal(model.upper_limits_rad, [r[1] for r in ranges])
    path = tmp_path / "ur5.toml"
    # the line needs joint 1 (the pan) well past 0.05 rad: the range stops it there
    path.write_text(ur5_case_text(position_limits_rad=ranges).replace("dp = [0.05, 0.0, 0.0]", "dp = [0.0, 0.2, 0.0]"))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    q = np.load(tmp_path / "out" / "log.npz")["q"]
    assert q[:, 0].max() <= 0.05 + 1e-12 and q[:, 0].max() > 0.05 - 1e-6  # reached the limit, never past it
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["range_limit_intervals_s"]


@pytest.mark.parametrize(
    ("ranges", "message"),
    [
        ([[-1.0, 1.0]] * 5, "error: robot.position_limits_rad: must have 6 pairs [lower, upper], got shape (5, 2)"),
        ([[1.0, -1.0]] * 6, "error: robot.position_limits_rad: joint 'shoulder_pan_joint': lower 1 must be below"),
        ([[0.0]] * 6, "error: robot.position_limits_rad[0]: must have 2 elements, got 1"),
        ("wide", "error: robot.position_limits_rad: must be a list of [lower, upper] pairs, got 'wide'"),
    ],
)
def test_bad_ranges_are_one_line(tmp_path, capsys, ranges, message):
    assert_case_file_refused(tmp_path, capsys, ur5_case_text(position_limits_rad=ranges), message)


def test_a_prismatic_joint_in_the_chain_moves_along_its_axis_as_the_plant_says(tmp_path, rng):
    joint_3 = '<joint name="joint_3" type="revolute">'
    text = URDF_PATH.read_text().replace(joint_3, joint_3.replace("revolute", "prismatic"))
    assert 'type="prismatic"' in text
    urdf = tmp_path / "irb2000_prismatic.urdf"
    urdf.write_text(text)
    model = PlantKinematics(urdf, "tool0", "base_link")
    assert model.kinematics_source == "compiled serial chain"
    for q in rng.uniform(model.lower_limits_rad, model.upper_limits_rad, size=(100, 6)):
        for ours, plants in zip(model.pose_and_jacobian(q), model._plant_pose_and_jacobian(q), strict=True):
            np.testing.assert_allclose(ours, plants, rtol=0, atol=1e-12)
