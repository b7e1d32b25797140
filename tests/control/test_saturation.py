"""Increment saturation: each joint clipped to its speed limit and its range, and the flags that say so."""

from __future__ import annotations

import numpy as np
import pytest

from irb_drake.model.robot import CONTROL_PERIOD_S as T
from irb_drake.model.robot import IRB2000
from tests.law import saturate


def test_speed_saturation_clips_each_joint_to_its_limit():
    q = np.zeros(6)
    q[2] = -1.5
    dq = np.array([1.0, -1.0, 0.001, 0.0, 0.06, -0.07])
    out = saturate(q, dq, T)
    limit = IRB2000.speed_limits * T
    np.testing.assert_allclose(out.dq_rad, [limit[0], -limit[1], 0.001, 0.0, 0.06, -limit[5]])
    assert out.speed_saturated.tolist() == [True, True, False, False, False, True]
    assert not out.range_clamped.any()


def test_increment_at_exactly_the_limit_counts_as_saturated():
    limit = IRB2000.speed_limits * T
    q = np.array([0, 0, -1.5, 0, 0, 0.0])
    out = saturate(q, limit, T)
    np.testing.assert_array_equal(out.dq_rad, limit)
    assert out.speed_saturated.all()


def test_range_clamping_stops_at_the_limit():
    q = np.array([0.98, -0.845, -0.495, 0.0, 1.999, -3.13])
    dq = np.array([0.02, -0.02, 0.01, 0.0, 0.01, -0.02])
    out = saturate(q, dq, T)
    q_next = q + out.dq_rad
    np.testing.assert_allclose(q_next[[0, 1, 2, 4, 5]], [0.99, -0.85, -0.49, 2.0, -3.14])
    assert out.range_clamped.tolist() == [True, True, True, False, True, True]


def test_a_joint_outside_its_range_never_moves_further_out_or_jumps_back():
    q = np.array([1.2, 0, -1.5, 0, 0, 0.0])  # joint 1 beyond +0.99
    out = saturate(q, np.array([0.01, 0, 0, 0, 0, 0]), T)
    assert out.dq_rad[0] == 0.0
    back = saturate(q, np.array([-1.0, 0, 0, 0, 0, 0]), T)
    assert back.dq_rad[0] == pytest.approx(-IRB2000.speed_limits[0] * T)


def test_increments_within_limits_are_passed_unchanged(rng):
    q = rng.uniform(IRB2000.lower_limits + 0.1, IRB2000.upper_limits - 0.1, size=(100, 6))
    dq = rng.uniform(-1, 1, size=(100, 6)) * IRB2000.speed_limits * T * 0.99
    out = saturate(q, dq, T)
    np.testing.assert_array_equal(out.dq_rad, dq)
    assert not out.speed_saturated.any() and not out.range_clamped.any()
