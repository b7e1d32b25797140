"""Increment saturation and the linear-segment-with-parabolic-blends path."""

from __future__ import annotations

import numpy as np
import pytest

from irb_drake.model.robot import CONTROL_PERIOD_S as T
from irb_drake.model.robot import IRB2000
from irb_drake.motion.blended_line import blend_profile, cruise_speed_m_s, desired_motion

from .law import saturate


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


def test_blend_profile_end_points_continuity_and_speeds():
    duration, blend = 1.5, 0.2
    t = np.linspace(-0.1, 1.6, 17001)
    s = blend_profile(t, duration, blend)
    assert s.s[0] == 0.0 and s.s[-1] == 1.0
    np.testing.assert_allclose(blend_profile(duration, duration, blend).s, 1.0)
    cruise = 1 / (duration - blend)
    np.testing.assert_allclose(blend_profile(0.75, duration, blend).s_dot, cruise)
    np.testing.assert_allclose(blend_profile(0.75, duration, blend).s, 0.5)  # symmetric
    assert np.abs(np.diff(s.s)).max() < 1e-4  # continuous position
    assert np.abs(np.diff(s.s_dot)).max() < 1e-2  # continuous velocity
    # s_dot is the derivative of s, s_ddot that of s_dot
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(s.s, dt)[1:-1], s.s_dot[1:-1], atol=2e-3)
    assert np.all((s.s_ddot == 0) | np.isclose(np.abs(s.s_ddot), cruise / blend))
    assert np.isclose(np.abs(s.s_ddot), cruise / blend).any()


def test_desired_motion_moves_dp_at_the_cruise_speed():
    p0 = np.array([0.1, 0.9, 0.8])
    dp = np.array([0.18, 0.45, -0.45])
    p, v = desired_motion(np.array([0.0, 0.75, 1.5, 2.0]), p0, dp, 1.5, 0.2)
    np.testing.assert_allclose(p[0], p0)
    np.testing.assert_allclose(p[2], p0 + dp)
    np.testing.assert_allclose(p[3], p0 + dp)
    np.testing.assert_allclose(np.linalg.norm(v[1, :3]), cruise_speed_m_s(dp, 1.5, 0.2))
    np.testing.assert_allclose(cruise_speed_m_s(dp, 1.5, 0.2), 0.509, atol=1e-3)  # "about 0.5 m/s"
    np.testing.assert_array_equal(v[:, 3:], 0.0)
    np.testing.assert_array_equal(v[3], 0.0)
