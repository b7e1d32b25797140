"""The feedback law: the gain shaping (eq. 27) and the pose and orientation errors (eq. 26), against the equations
written here."""

from __future__ import annotations

import numpy as np
import pytest

from irb_drake.control.feedback import feedback_shaping, orientation_errors
from irb_drake.control.feedback import pose_error as _pose_error


def pose_error(p, R, p_d, R_d):
    e = np.empty(6)
    _pose_error(*(np.asarray(x, dtype=float) for x in (p, R, p_d, R_d)), e)
    return e


def orientation_error(R, R_d):
    return orientation_errors(R, R_d)


def test_rho_law_break_points():
    eps = 0.04
    assert feedback_shaping(0.0, eps, True) == 0.0
    assert feedback_shaping(eps, eps, True) == 0.0  # inside (boundary included): off
    assert feedback_shaping(2.5 * eps, eps, True) == pytest.approx(0.25)
    assert feedback_shaping(4 * eps, eps, True) == 1.0
    assert feedback_shaping(4 * eps * (1 - 1e-9), eps, True) == pytest.approx(1.0)  # continuous at 4 eps
    assert feedback_shaping(1.0, eps, True) == 1.0
    assert feedback_shaping(0.0, eps, False) == 1.0  # the ablation: no shaping
    s = np.linspace(0, 0.3, 301)
    assert np.all(np.diff([feedback_shaping(x, eps, True) for x in s]) >= 0)


def rotation(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


@pytest.mark.parametrize("angle", [1e-3, 0.1, 1.0, 2.5])
def test_orientation_error_is_sin_theta_about_the_error_axis(rng, angle):
    R = rotation(rng.normal(size=3), rng.uniform(0, 3))
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    R_d = rotation(axis, angle) @ R  # desired = actual turned by angle about axis (base frame)
    np.testing.assert_allclose(orientation_error(R, R_d), np.sin(angle) * axis, atol=1e-12)


def test_pose_error_stacks_translation_over_orientation(rng):
    R = rotation([1, 2, 3], 0.4)
    e = pose_error([1.0, 2.0, 3.0], R, [1.5, 2.0, 2.0], R)
    np.testing.assert_allclose(e, [0.5, 0.0, -1.0, 0, 0, 0], atol=1e-15)
