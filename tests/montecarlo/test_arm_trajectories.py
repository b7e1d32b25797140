"""Any arm's runs are drawn for the arm's joints as they are: without limits, or with none to be found."""

from __future__ import annotations

import numpy as np
import pytest

from irb_drake.errors import InputError
from irb_drake.io.parameters import IKParameters
from irb_drake.io.robot_spec import RobotSpec
from irb_drake.model.plant_kinematics import PlantKinematics
from irb_drake.montecarlo.arm_trajectories import ARM_KINDS, draw_arm_trajectory
from irb_drake.montecarlo.cli_options import study_robot
from tests.model.small_arm import urdf_text


def _continuous_first_joint(tmp_path):
    text = urdf_text()
    first = text.index('<joint name="j1" type="revolute">')
    text = text[:first] + text[first:].replace('type="revolute"', 'type="continuous"', 1).replace(
        'lower="-3" upper="3" ', "", 1
    )
    (tmp_path / "arm.urdf").write_text(text)
    return tmp_path / "arm.urdf"


@pytest.mark.parametrize("kind", [kind for kind in ARM_KINDS if kind != "elbow"])  # the small arm has no elbow
def test_an_arm_with_a_joint_without_limits_draws_every_kind(tmp_path, kind):
    path = _continuous_first_joint(tmp_path)
    model = PlantKinematics(path, "l6", "l0")
    assert np.isinf(model.upper_limits_rad[0])
    robot = RobotSpec(path, "l6", "l0")
    for run in range(5):
        trajectory = draw_arm_trajectory(np.random.default_rng([0, run]), run, kind, IKParameters(), model, robot)
        assert np.all(np.isfinite(trajectory.case.q0)) and abs(trajectory.case.q0[0]) <= np.pi + 1.0
        if kind == "range limit":  # the joint at its limit is one that has limits
            q_s = trajectory.q_singular_rad
            at_limit = np.isclose(q_s, model.lower_limits_rad) | np.isclose(q_s, model.upper_limits_rad)
            assert at_limit.any() and not at_limit[0]


def test_an_arm_whose_runs_cannot_be_drawn_is_refused_in_one_line_before_the_study(tmp_path):
    (tmp_path / "arm.urdf").write_text(urdf_text().replace('lower="-3" upper="3"', 'lower="-0.01" upper="0.01"'))
    (tmp_path / "robot.toml").write_text('[robot]\nmodel = "arm.urdf"\nend_effector_frame = "l6"\nbase_frame = "l0"\n')
    with pytest.raises(
        InputError,
        match=r"^--robot: no singular configuration of 'arm' within its joint ranges in \d+ "
        r"draws of each kind$",
    ):
        study_robot(str(tmp_path / "robot.toml"))


@pytest.mark.parametrize("kind", ["range limit", "free"])
def test_range_limit_and_free_runs_of_the_ur5_stay_out_of_the_singular_region(kind):
    from importlib.metadata import distribution
    from pathlib import Path

    from irb_drake.montecarlo.cli_options import DEFAULT_PARAMETERS

    share = Path(str(distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data")))
    urdf = share / "robots/ur_description/urdf/ur5_robot.urdf"
    model = PlantKinematics(urdf, "tool0", "base_link", packages={"example-robot-data": share})
    robot = RobotSpec(urdf, "tool0", "base_link", packages=(("example-robot-data", str(share)),))
    for run in range(40):
        trajectory = draw_arm_trajectory(np.random.default_rng([0, run]), run, kind, DEFAULT_PARAMETERS, model, robot)
        for q in (trajectory.q_singular_rad, np.array(trajectory.case.q0)):
            sigma6 = np.linalg.svd(model.pose_and_jacobian(q)[2], compute_uv=False)[5]  # a full SVD
            assert sigma6 >= DEFAULT_PARAMETERS.epsilon, (run, q)
