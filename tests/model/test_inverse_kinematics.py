"""Closed-form inverse kinematics: round trips through the forward kinematics."""

from __future__ import annotations

import numpy as np

from irb_drake.model.inverse_kinematics import inverse_kinematics
from irb_drake.model.kinematics import kinematics
from tests.conftest import random_configurations


def test_recovers_the_configuration_nearest_the_reference(rng):
    for q in random_configurations(rng, 1000):
        k = kinematics(q)
        sol = inverse_kinematics(k.p_m, k.R, q + rng.normal(scale=0.05, size=6))
        assert sol.reachable, sol.reason
        np.testing.assert_allclose(sol.q_rad, q, atol=1e-7)


def test_the_other_wrist_branch_gives_the_same_pose(rng):
    q = np.array([0.1, 0.2, -1.4, 0.5, 0.6, -0.3])
    flipped = q.copy()
    flipped[3:] = [q[3] - np.pi, -q[4], q[5] + np.pi]  # (q4 + pi, -q5, q6 + pi) modulo 2 pi
    k = kinematics(q)
    sol = inverse_kinematics(k.p_m, k.R, flipped)
    np.testing.assert_allclose(sol.q_rad, flipped, atol=1e-9)
    np.testing.assert_allclose(kinematics(sol.q_rad).R, k.R, atol=1e-12)


def test_wrist_singular_pose_keeps_joint_4_from_the_reference():
    q = np.array([0.1, 0.2, -1.4, 0.5, 0.0, -0.3])
    k = kinematics(q)
    reference = q.copy()
    reference[3] = 0.9
    sol = inverse_kinematics(k.p_m, k.R, reference)
    assert sol.reachable
    assert sol.q_rad[3] == 0.9
    np.testing.assert_allclose(kinematics(sol.q_rad).p_m, k.p_m, atol=1e-12)
    np.testing.assert_allclose(kinematics(sol.q_rad).R, k.R, atol=1e-12)


def test_out_of_reach_target_is_flagged():
    sol = inverse_kinematics(np.array([0.0, 3.0, 0.5]), np.eye(3), np.zeros(6))
    assert not sol.reachable
    assert "out of reach" in sol.reason
    assert np.isfinite(sol.q_rad).all()
