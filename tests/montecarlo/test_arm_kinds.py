"""Any arm's singular runs pass through each kind of singularity it has, wrist, elbow and shoulder, one kind each.

The oracles: the measures written again with numpy's full SVD; the UR5's singular sets as its geometry states them,
from MultibodyPlant's joint axes (wrist: axes 4 and 6 parallel; elbow: the axes of joints 2, 3 and 4 in one plane;
shoulder: the point where axes 5 and 6 meet in the plane of axes 1 and 2); sigma6 of Drake's own Jacobian.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from irb_drake.io.robot_spec import RobotSpec
from irb_drake.model.arm import compiled_arm
from irb_drake.model.plant_kinematics import PlantKinematics
from irb_drake.montecarlo.arm_lines import kind_measures
from irb_drake.montecarlo.arm_trajectories import SINGULAR_KINDS, SINGULAR_SIGMA, arm_kinds, draw_arm_trajectory
from irb_drake.montecarlo.cli_options import DEFAULT_PARAMETERS
from irb_drake.montecarlo.report import _kinds_sentence
from irb_drake.montecarlo.study_spec import StudySpec

from ..arms import PACKAGES, PANDA, UR5, plant_of

PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))


def _ur5():
    model = PlantKinematics(UR5, "tool0", "base_link", packages=PACKAGES)
    return model, RobotSpec(UR5, "tool0", "base_link", packages=tuple((k, str(v)) for k, v in PACKAGES.items()))


def _measures_by_numpy(model, q):
    """:func:`kind_measures` as its docstring states it, with numpy's full SVD."""
    p, _, J = model.pose_and_jacobian(q)
    n = J.shape[1]
    v, z = J[:3], J[3:]
    foot = p[:, None] + np.cross(z.T, v.T).T  # each axis's point nearest p

    def nearest(a, b):  # the point of axis a nearest axis b
        d, c = foot[:, b] - foot[:, a], z[:, a] @ z[:, b]
        return foot[:, a] + ((d @ z[:, a]) - c * (d @ z[:, b])) / (1 - c * c) * z[:, a]

    def velocities(x, joints):
        return np.array([v[:, j] + np.cross(z[:, j], x - p) for j in joints]).T

    elbow = velocities(nearest(n - 3, n - 2), [n - 5, n - 4])
    arm = velocities(nearest(n - 2, n - 1), range(n - 2))
    return (
        np.linalg.svd(z[:, n - 3 :], compute_uv=False)[2],
        np.linalg.svd(elbow, compute_uv=False)[1] / np.linalg.norm(elbow, axis=0).max(),
        np.linalg.svd(arm, compute_uv=False)[2] / np.linalg.norm(arm, axis=0).max(),
    )


@pytest.mark.parametrize("which", ["ur5", "panda"])
def test_the_kind_measures_are_those_of_their_definition(which, rng):
    if which == "ur5":
        model = _ur5()[0]
    else:
        model = PlantKinematics(PANDA, "panda_link8", "panda_link0", packages=PACKAGES, joints=PANDA_ARM)
    arm = compiled_arm(model)
    for _ in range(20):
        q = rng.uniform(-3, 3, model.num_joints)
        np.testing.assert_allclose(kind_measures(q, arm), _measures_by_numpy(model, q), rtol=1e-9, atol=1e-12)


def _ur5_geometry(plant, q):
    """How far the UR5 is, at ``q``, from its three singular sets, by MultibodyPlant's joint axes: the sine of the
    angle between axes 4 and 6; the distance [m] of axis 4 from the plane of axes 2 and 3 (parallel axes); the
    distance [m] of the point where axes 5 and 6 meet from the plane of axes 1 and 2."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    axes = []
    joints = [
        plant.GetJointByName(name)
        for name in (
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint",
        )
    ]
    for joint in joints:
        X = joint.frame_on_child().CalcPoseInWorld(context)
        axes.append((X.translation(), X.rotation().matrix() @ joint.revolute_axis()))
    (o1, z1), (o2, z2), (o3, _), (o4, z4), (o5, z5), (o6, z6) = axes
    wrist = np.linalg.norm(np.cross(z4, z6))
    in_plane = np.cross(o3 - o2, z2)  # the plane of axes 2 and 3 holds z2 and o3 - o2
    elbow = abs((o4 - o2) @ in_plane) / np.linalg.norm(in_plane)
    n = np.cross(z5, z6)  # axes 5 and 6 meet where their common normal has length zero
    t = np.cross(o6 - o5, z6) @ n / (n @ n)
    meet = o5 + t * z5
    normal = np.cross(z1, z2)
    shoulder = abs((meet - o1) @ normal) / np.linalg.norm(normal)
    return wrist, elbow, shoulder


def test_the_ur5s_singular_runs_pass_through_its_wrist_elbow_and_shoulder_singularities_one_at_a_time():
    """Fails before the fix: the UR5's runs were of one kind, ``singular``, by sigma6 alone (186 of 200 shoulder, 0
    wrist)."""
    model, robot = _ur5()
    plant = plant_of(str(UR5))
    context = plant.CreateDefaultContext()
    assert arm_kinds(model, robot) == (*SINGULAR_KINDS, "range limit", "free")
    for k, kind in enumerate(SINGULAR_KINDS):
        for run in range(6):
            q_s = draw_arm_trajectory(
                np.random.default_rng([0, run]), run, kind, DEFAULT_PARAMETERS, model, robot
            ).q_singular_rad
            plant.SetPositions(context, q_s)
            J = plant.CalcJacobianSpatialVelocity(
                context,
                JacobianWrtVariable.kQDot,
                plant.GetFrameByName("tool0"),
                np.zeros(3),
                plant.world_frame(),
                plant.world_frame(),
            )
            assert np.linalg.svd(J, compute_uv=False)[5] < SINGULAR_SIGMA
            distances = np.array(_ur5_geometry(plant, q_s))
            assert distances[k] < 2e-3, (kind, run, distances)  # its own kind
            assert np.delete(distances, k).min() > 5e-3, (kind, run, distances)  # and no other


def test_an_arm_without_a_kind_within_its_ranges_takes_the_others():
    """The Panda's elbow (joint 4) is stretched at q4 = 0, beyond its range: its runs take wrist and shoulder."""
    model = PlantKinematics(PANDA, "panda_link8", "panda_link0", packages=PACKAGES, joints=PANDA_ARM)
    assert model.upper_limits_rad[3] < 0
    robot = RobotSpec(
        PANDA, "panda_link8", "panda_link0", joints=PANDA_ARM, packages=tuple((k, str(v)) for k, v in PACKAGES.items())
    )
    kinds = arm_kinds(model, robot)
    assert kinds == ("wrist", "shoulder", "range limit", "free")
    spec = StudySpec(seed=0, runs=8, chunk_size=4, robot=robot.to_table(), arm_kinds=kinds)
    assert spec.kinds == kinds
    assert "No `elbow` configuration was found" in _kinds_sentence(spec)
    assert StudySpec.from_json(spec.to_json()) == spec


def test_a_manifest_whose_kinds_do_not_fit_its_robot_is_refused():
    spec = StudySpec(seed=0, runs=8, chunk_size=4)
    with pytest.raises(ValueError, match="arm_kinds"):
        StudySpec.from_json({**spec.to_json(), "arm_kinds": ["wrist"]})  # the IRb 2000 has its own kinds
    with pytest.raises(ValueError, match="arm_kinds"):
        StudySpec.from_json({**spec.to_json(), "robot": {"model": "/a.urdf"}, "arm_kinds": ["knee"]})
