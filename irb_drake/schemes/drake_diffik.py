"""Drake's differential inverse kinematics (``DoDifferentialInverseKinematics``) as a velocity law.

Drake solves, each cycle, a small QP: the joint velocity whose end-effector
velocity is the largest feasible scaling ``alpha in [0, 1]`` of the commanded
one, within the joint velocity limits and the joint position limits reached in
one time step (Drake's ``DifferentialInverseKinematicsParameters``).  At a
singularity it keeps the direction of the command and slows down.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DifferentialInverseKinematicsStatus,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from irb_drake.io.parameters import IKParameters
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000, RobotTable
from irb_drake.model.urdf import add_irb2000
from irb_drake.schemes.catalog import CatalogEntry, velocity_law_controller


class DrakeDifferentialIK:
    """``qdot = law(q, v)`` through Drake's QP; holds a MultibodyPlant of the URDF."""

    def __init__(self, *, period_s: float = CONTROL_PERIOD_S, robot: RobotTable = IRB2000):
        self.plant = MultibodyPlant(0.0)
        add_irb2000(self.plant, robot)
        self.plant.Finalize()
        self.context = self.plant.CreateDefaultContext()
        self.frame = self.plant.GetFrameByName("tool0")
        self.parameters = DifferentialInverseKinematicsParameters(6, 6)
        self.parameters.set_time_step(period_s)
        self.parameters.set_joint_velocity_limits((-robot.speed_limits, robot.speed_limits))
        self.parameters.set_joint_position_limits((robot.lower_limits, robot.upper_limits))
        self.statuses: dict[str, int] = {}

    def __call__(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        self.plant.SetPositions(self.context, q)
        V_WE = np.concatenate([v[3:], v[:3]])  # Drake stacks [angular; linear]
        result = DoDifferentialInverseKinematics(self.plant, self.context, V_WE, self.frame, self.parameters)
        name = str(result.status).rsplit(".", 1)[-1]
        self.statuses[name] = self.statuses.get(name, 0) + 1
        if result.status != DifferentialInverseKinematicsStatus.kSolutionFound:
            return np.zeros(6)
        return np.asarray(result.joint_velocities).reshape(6)


def _controller(params: IKParameters) -> LeafSystem:
    return velocity_law_controller("drake_differential_ik", DrakeDifferentialIK(), params)


RANK = 10
SCHEMES = (
    CatalogEntry(
        "drake-diffik",
        "Drake DifferentialIK (QP)",
        "DoDifferentialInverseKinematics: largest feasible scaling of v within speed and position limits",
        _controller,
    ),
)
