"""Joint increment saturation: speed limits per period and the joint range.

The servo plant applies it to what it is commanded; the controller applies the
same function to what it commands, so no over-limit increment ever leaves it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .robot import IRB2000, RobotTable

#: A joint counts as speed-saturated when its increment is within this relative
#: margin of the limit, so a command the controller already limited still shows.
SATURATION_TOLERANCE = 1e-9


class SaturatedIncrements(NamedTuple):
    dq_rad: np.ndarray  # (..., 6) increments that respect both limits [rad]
    speed_saturated: np.ndarray  # (..., 6) bool: at or beyond the speed limit
    range_clamped: np.ndarray  # (..., 6) bool: the increment ends at (or was cut back to) a range limit


def saturate_increments(
    q_rad: np.ndarray, dq_rad: np.ndarray, period_s: float, robot: RobotTable = IRB2000
) -> SaturatedIncrements:
    """Limit increments ``dq`` at joint angles ``q`` to ``|dq| <= qdot_max T`` and the range.

    A joint already outside its range (which only bad input can cause) may stay
    where it is or move back, never further out, and never faster than its limit.
    """
    q = np.asarray(q_rad, dtype=float)
    dq = np.asarray(dq_rad, dtype=float)
    max_step = robot.speed_limits * period_s
    dq_speed = np.clip(dq, -max_step, max_step)
    speed_saturated = np.abs(dq) >= max_step * (1.0 - SATURATION_TOLERANCE)
    lower = np.minimum(robot.lower_limits, q)
    upper = np.maximum(robot.upper_limits, q)
    target = q + dq_speed
    beyond = (target < lower) | (target > upper)
    dq_applied = np.where(beyond, np.clip(target, lower, upper) - q, dq_speed)
    # "at or beyond", so that an increment the controller already cut back to the limit still shows
    range_clamped = (target <= lower) | (target >= upper)
    return SaturatedIncrements(dq_applied, speed_saturated, range_clamped)
