"""Drake LeafSystems: thin wrappers that declare ports and state and call the math."""

from .dls_ik import DampedLeastSquaresIK
from .joint_servo import JointIncrementServo
from .sv_monitor import SingularValueMonitor
from .trajectory_source import CartesianTrajectorySource

__all__ = [
    "CartesianTrajectorySource",
    "DampedLeastSquaresIK",
    "JointIncrementServo",
    "SingularValueMonitor",
]
