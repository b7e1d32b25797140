"""Drake LeafSystems: thin wrappers that declare ports and state and call the math."""

from irb_drake.systems.cartesian_trajectory_source import CartesianTrajectorySource
from irb_drake.systems.damped_least_squares_ik import DampedLeastSquaresIK
from irb_drake.systems.damped_least_squares_integrator import DampedLeastSquaresIntegrator
from irb_drake.systems.ik_controller import IKController
from irb_drake.systems.joint_increment_servo import JointIncrementServo
from irb_drake.systems.pose_trajectory_source import PoseTrajectorySource
from irb_drake.systems.singular_value_monitor import SingularValueMonitor

__all__ = [
    "CartesianTrajectorySource",
    "DampedLeastSquaresIK",
    "DampedLeastSquaresIntegrator",
    "IKController",
    "JointIncrementServo",
    "PoseTrajectorySource",
    "SingularValueMonitor",
]
