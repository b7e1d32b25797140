"""The desired path: the linear segment with parabolic blends, its end points, continuity and speeds."""

from __future__ import annotations

import numpy as np

from irb_drake.motion.blended_line import blend_profile, cruise_speed_m_s, desired_motion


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
