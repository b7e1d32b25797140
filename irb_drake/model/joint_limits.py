"""The joint limits of an arm, as one typed record: what the fault gate, the law and the servo read.

The compiled code reads the record's arrays without Python: one record passes where three arrays did.
"""

from __future__ import annotations

import cython
import numpy as np


@cython.cclass
class JointLimits:
    """The limits of an arm of ``n`` joints: the range ``[lower_rad, upper_rad]`` and the speed limit
    ``speed_rad_s`` of each joint (n,) [rad, rad/s; m, m/s for a prismatic joint]."""

    def __init__(self, lower_rad, upper_rad, speed_rad_s):
        lower, upper, speed = (np.array(x, dtype=float).reshape(-1) for x in (lower_rad, upper_rad, speed_rad_s))
        if not lower.shape == upper.shape == speed.shape:
            raise ValueError(f"joint limits of different lengths: {lower.shape}, {upper.shape}, {speed.shape}")
        for x in (lower, upper, speed):
            x.setflags(write=False)
        self.lower_rad = lower
        self.upper_rad = upper
        self.speed_rad_s = speed
        self.num_joints = lower.shape[0]

    def __reduce__(self):
        return (JointLimits, (np.asarray(self.lower_rad), np.asarray(self.upper_rad), np.asarray(self.speed_rad_s)))


def joint_limits(model) -> JointLimits:
    """The limits of a :class:`~irb_drake.model.kinematics.KinematicModel`, as a record."""
    return JointLimits(model.lower_limits_rad, model.upper_limits_rad, model.speed_limits_rad_s)
