"""The arms the tests drive besides the IRb 2000: the UR5 and the Panda of PyPI's ``example-robot-data``, their
MultibodyPlants, poses from MultibodyPlant, Drake's parameters with an arm's limits, and starts the tests share."""

from __future__ import annotations

import logging
from importlib.metadata import distribution
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import DifferentialInverseKinematicsParameters
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

ROBOTS = Path(str(distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data")))
PACKAGES = {"example-robot-data": ROBOTS}
UR5 = ROBOTS / "robots/ur_description/urdf/ur5_robot.urdf"
PANDA = ROBOTS / "robots/panda_description/urdf/panda.urdf"
#: The control period of the drop-in tests [s].
T = 0.012
PANDA_JOINTS = [f"panda_joint{i}" for i in range(1, 8)]
#: A UR5 0.02 rad from its wrist singularity (wrist 2 at 0).
UR5_NEAR_WRIST = np.array([0.0, -1.2, 1.6, -1.9, 0.02, 0.0])
#: A UR5 start from which a target 1 m away is out of reach.
UR5_OUT_OF_REACH_START = np.array([0.0, -1.2, 1.6, -1.9, -1.2, 0.0])
PANDA_START = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785])


def plant_of(urdf, base: str | None = None) -> MultibodyPlant:
    """A finalized MultibodyPlant of ``urdf``, its frame ``base`` welded to the world where given."""
    logging.getLogger("drake").setLevel(logging.ERROR)
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    for name, folder in PACKAGES.items():
        parser.package_map().Add(name, folder)
    parser.AddModels(urdf)
    if base is not None:
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base))
    plant.Finalize()
    return plant


def pose(plant, frame, q) -> RigidTransform:
    """MultibodyPlant's pose of ``frame`` in the world at all the plant's positions ``q``."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return plant.CalcRelativeTransform(context, plant.world_frame(), plant.GetFrameByName(frame))


def drake_parameters(plant, model, lower, upper) -> DifferentialInverseKinematicsParameters:
    """Drake's parameters with the controlled joints' range ``[lower, upper]`` and ``model``'s speed limits."""
    params = DifferentialInverseKinematicsParameters(plant.num_positions(), plant.num_velocities())
    all_lower = model.with_controlled(plant.GetPositionLowerLimits(), lower)
    all_upper = model.with_controlled(plant.GetPositionUpperLimits(), upper)
    speed = model.with_controlled(np.ones(plant.num_velocities()), model.speed_limits_rad_s)
    params.set_joint_position_limits((all_lower, all_upper))
    params.set_joint_velocity_limits((-speed, speed))
    return params


#: The UR5's joints with the first two swapped: not its chain's order.
UR5_SHUFFLED_JOINTS = (
    "shoulder_lift_joint",
    "shoulder_pan_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
