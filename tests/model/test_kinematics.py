"""Closed-form kinematics against Drake's MultibodyPlant, finite differences and the paper."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from irb_drake.model.kinematics import (
    elbow_singular_q3,
    elbow_singularity_function,
    forward_kinematics,
    jacobian,
    kinematics,
    shoulder_singular_q2,
    shoulder_singularity_function,
    wrist_centre,
)
from irb_drake.model.robot import IRB2000
from tests.conftest import random_configurations


def drake_pose_and_jacobian(plant, context, q):
    plant.SetPositions(context, q)
    tool = plant.GetFrameByName("tool0")
    X = tool.CalcPoseInWorld(context)
    J_spatial = plant.CalcJacobianSpatialVelocity(
        context, JacobianWrtVariable.kQDot, tool, np.zeros(3), plant.world_frame(), plant.world_frame()
    )
    # Drake stacks [angular; linear]; the paper's J is [linear; angular].
    return X.translation(), X.rotation().matrix(), np.vstack([J_spatial[3:], J_spatial[:3]])


def test_pose_and_jacobian_match_multibody_plant_at_1000_configurations(plant_and_context, rng):
    plant, context = plant_and_context
    qs = random_configurations(rng, 1000)
    k = kinematics(qs)  # the whole batch at once
    for i, q in enumerate(qs):
        p, R, J = drake_pose_and_jacobian(plant, context, q)
        np.testing.assert_allclose(k.p_m[i], p, atol=1e-9)
        np.testing.assert_allclose(k.R[i], R, atol=1e-9)
        np.testing.assert_allclose(k.J[i], J, atol=1e-9)


def test_single_configuration_equals_batch_entry(rng):
    qs = random_configurations(rng, 5)
    batch = kinematics(qs)
    for i, q in enumerate(qs):
        single = kinematics(q)
        for a, b in zip(single, batch, strict=True):
            np.testing.assert_array_equal(a, b[i])


def test_jacobian_linear_rows_are_derivative_of_position(rng):
    h = 1e-6
    for q in random_configurations(rng, 20):
        J = jacobian(q)
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            dp = (forward_kinematics(q + dq)[0] - forward_kinematics(q - dq)[0]) / (2 * h)
            np.testing.assert_allclose(J[:3, i], dp, atol=1e-8)


def test_jacobian_angular_rows_are_derivative_of_orientation(rng):
    h = 1e-6
    for q in random_configurations(rng, 20):
        J = jacobian(q)
        R = forward_kinematics(q)[1]
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            R_dot = (forward_kinematics(q + dq)[1] - forward_kinematics(q - dq)[1]) / (2 * h)
            W = R_dot @ R.T  # skew(omega)
            np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], J[3:, i], atol=1e-8)


def test_sanity_pose_of_the_notes():
    q = np.array([0.0, 0.0, -np.pi / 2, 0.0, 0.0, 0.0])
    k = kinematics(q)
    np.testing.assert_allclose(k.p_wc_m, [0.0, 0.850, 0.835], atol=1e-12)
    np.testing.assert_allclose(k.p_m, [0.0, 0.950, 0.835], atol=1e-12)
    np.testing.assert_allclose(k.R[:, 2], [0.0, 1.0, 0.0], atol=1e-12)  # tool along +y
    # positive q2 tilts the upper arm (and so the wrist) towards -y
    tilted = wrist_centre(q + np.array([0.0, 0.1, 0.0, 0.0, 0.0, 0.0]))
    assert tilted[1] < k.p_wc_m[1]


def test_rotation_is_orthonormal(rng):
    R = kinematics(random_configurations(rng, 100)).R
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


def test_wrist_axes_match_jacobian_columns_and_normal_is_unit(rng):
    k = kinematics(random_configurations(rng, 50))
    np.testing.assert_allclose(k.z4, k.J[:, 3:, 3])
    np.testing.assert_allclose(k.z5, k.J[:, 3:, 4])
    n = np.cross(k.z4, k.z5)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-12)


def test_wrist_singularity_q5_zero_gives_zero_singular_value(rng):
    qs = random_configurations(rng, 50)
    qs[:, 4] = 0.0
    sigma = np.linalg.svd(jacobian(qs), compute_uv=False)
    assert sigma[:, -1].max() < 1e-12
    assert sigma[:, -2].min() > 1e-3  # only one direction is lost


@pytest.mark.parametrize("q3", [-1.5708, -1.2, -0.6])
def test_shoulder_singularity_formula_gives_zero_singular_value(q3):
    q2 = shoulder_singular_q2(q3)
    assert q2 is not None
    q = np.array([0.3, q2, q3, 0.7, 0.9, -0.4])
    assert abs(shoulder_singularity_function(q)) < 1e-12
    np.testing.assert_allclose(wrist_centre(q)[:2], 0.0, atol=1e-12)  # wrist centre on the joint 1 axis
    sigma = np.linalg.svd(jacobian(q), compute_uv=False)
    assert sigma[-1] < 1e-12
    assert sigma[-2] > 1e-3


def test_elbow_singularity_lies_outside_q3_range_and_is_singular():
    roots = elbow_singular_q3()
    np.testing.assert_allclose(roots[0], -0.146, atol=1e-3)  # the value in the notes
    for q3 in roots:
        assert abs(elbow_singularity_function(q3)) < 1e-12
        assert not IRB2000.q_min_rad[2] <= q3 <= IRB2000.q_max_rad[2]
        q = np.array([0.2, 0.3, q3, 0.4, 0.8, 0.1])
        assert np.linalg.svd(jacobian(q), compute_uv=False)[-1] < 1e-12
    # and inside the range the elbow term never vanishes
    q3_in_range = np.linspace(IRB2000.q_min_rad[2], IRB2000.q_max_rad[2], 1001)
    assert np.abs(elbow_singularity_function(q3_in_range)).min() > 0.1


def test_the_other_wrist_branch_reaches_the_same_pose(rng):
    """(q4 + pi, -q5, q6 + pi) gives the same end-effector pose: the claim docs/results.md makes for Trajectory 1."""
    for q in random_configurations(rng, 50):
        flipped = q + np.array([0, 0, 0, np.pi, 0, np.pi])
        flipped[4] = -q[4]
        a, b = kinematics(q), kinematics(flipped)
        np.testing.assert_allclose(b.p_m, a.p_m, atol=1e-12)
        np.testing.assert_allclose(b.R, a.R, atol=1e-12)
