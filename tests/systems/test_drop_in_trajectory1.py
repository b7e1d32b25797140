"""Through the IRb 2000's Trajectory 1, a smaller singular region (``epsilon``) brings the drop-in's orientation
error within twice that of Drake's QP, with a smaller translation error than Drake's."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsIntegrator,
    DifferentialInverseKinematicsParameters,
)
from pydrake.trajectories import PiecewisePose

from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.model.urdf import URDF_PATH
from irb_drake.motion.blended_line import desired_motion_at
from irb_drake.studies.side_by_side import simulate_side_by_side
from irb_drake.systems import DampedLeastSquaresIntegrator
from irb_drake.systems.damped_least_squares_parameters import DROP_IN_IK, DampedLeastSquaresParameters

from ..arms import T, plant_of, pose


def test_epsilon_0_01_keeps_the_orientation_within_twice_drakes_and_the_translation_below_it():
    """Largest errors against the line at every sample, from MultibodyPlant's poses (orientation: the angle of
    R_d^T R).  Documented in ``docs/any_robot.md``; the setting was there before, not the measurement."""
    case = BUILTIN_CASES["traj1-wdls"]
    plant = plant_of(URDF_PATH, "base_link")
    E = plant.GetFrameByName("tool0")
    X0 = pose(plant, "tool0", np.array(case.q0))
    duration_s = case.duration + 0.5
    t = np.arange(round(duration_s / T) + 1) * T
    line = np.empty((t.size, 3))
    for k, x in enumerate(t):
        desired_motion_at(x, X0.translation(), np.array(case.dp), case.duration, case.blend, line[k], np.empty(6))
    trajectory = PiecewisePose.MakeLinear(list(t), [RigidTransform(X0.rotation(), p) for p in line])
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    speed = plant.GetVelocityUpperLimits()
    drake_parameters = DifferentialInverseKinematicsParameters(6, 6)
    drake_parameters.set_joint_position_limits((lower, upper))
    drake_parameters.set_joint_velocity_limits((-speed, speed))
    controllers = {
        "ours": DampedLeastSquaresIntegrator(
            plant, E, T, DampedLeastSquaresParameters(dataclasses.replace(DROP_IN_IK, epsilon=0.01))
        ),
        "drake": DifferentialInverseKinematicsIntegrator(plant, E, T, drake_parameters),
    }
    _, q, _ = simulate_side_by_side(trajectory, controllers, np.array(case.q0), duration_s)
    largest = {}
    for name, positions in q.items():
        poses = [pose(plant, "tool0", x) for x in positions]
        translation = [np.linalg.norm(X.translation() - p) for X, p in zip(poses, line, strict=True)]
        angle = [RotationMatrix(X0.rotation().matrix().T @ X.rotation().matrix()).ToAngleAxis().angle() for X in poses]
        largest[name] = (max(translation), max(angle))
    assert largest["ours"][1] <= 2.0 * largest["drake"][1]
    assert largest["ours"][0] < largest["drake"][0]
