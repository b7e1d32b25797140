"""Input faults of the controller: non-finite or absurd values at its ports.

:func:`input_fault_code` returns a bit mask per run (0 = inputs fine).  While
a fault is present the controller commands zero increments, holds its
estimate, reports the mask at its ``fault`` port and zero diagnostics, and the
run's summary lists the faulted intervals.
"""

from __future__ import annotations

import numpy as np

from .robot import IRB2000, RobotTable

FAULT_NAMES = {
    "joint_positions_not_finite": 1,
    "joint_positions_out_of_range": 2,
    "desired_position_invalid": 4,
    "desired_orientation_invalid": 8,
    "desired_velocity_not_finite": 16,
    "desired_velocity_absurd": 32,
}

#: Measured joint angles may exceed a range by this much [rad] before it is a fault (sensor noise).
RANGE_MARGIN_RAD = 0.05
#: A desired position farther than this from the base is absurd [m] (the arm reaches about 1.7 m).
MAX_POSITION_M = 100.0
#: Desired linear and angular speeds above these are absurd [m/s], [rad/s].
MAX_LINEAR_SPEED_M_S = 10.0
MAX_ANGULAR_SPEED_RAD_S = 50.0
#: A desired orientation whose R^T R differs from I by more than this is not a rotation.
ROTATION_TOLERANCE = 1e-6


def fault_names(code: int) -> list[str]:
    """The names of the flags set in ``code``."""
    return [name for name, bit in FAULT_NAMES.items() if int(code) & bit]


def _plausible(q, p_d, R_d, v_d, robot) -> bool:
    """A quick test that every run's inputs are fine (the common case); False sends to the detailed check."""
    total = q.sum() + p_d.sum() + R_d.sum() + v_d.sum()  # NaN and inf propagate into the sum
    if not np.isfinite(total):
        return False
    if (q < robot.lower_limits - RANGE_MARGIN_RAD).any() or (q > robot.upper_limits + RANGE_MARGIN_RAD).any():
        return False
    if np.abs(p_d).max() > MAX_POSITION_M:
        return False
    if np.abs(np.swapaxes(R_d, -1, -2) @ R_d - np.eye(3)).max() > ROTATION_TOLERANCE:
        return False
    if not (np.linalg.det(R_d) > 0).all():
        return False
    speed2 = np.square(v_d)
    return bool(
        (speed2[..., :3].sum(axis=-1) <= MAX_LINEAR_SPEED_M_S**2).all()
        and (speed2[..., 3:].sum(axis=-1) <= MAX_ANGULAR_SPEED_RAD_S**2).all()
    )


def input_fault_code(
    q_rad: np.ndarray, p_d_m: np.ndarray, R_d: np.ndarray, v_d: np.ndarray, robot: RobotTable = IRB2000
) -> np.ndarray:
    """Bit mask of :data:`FAULT_NAMES` for the controller's inputs, shape of the leading (run) dims."""
    q, p_d, R_d, v_d = (np.asarray(x, dtype=float) for x in (q_rad, p_d_m, R_d, v_d))
    # Absurd inputs (1e308) overflow to inf in these checks, which is what flags them: no warning.
    with np.errstate(invalid="ignore", over="ignore"):
        if _plausible(q, p_d, R_d, v_d, robot):
            return np.zeros(q.shape[:-1], dtype=np.int64)
        return _fault_bits(q, p_d, R_d, v_d, robot)


def _fault_bits(q, p_d, R_d, v_d, robot) -> np.ndarray:
    """The detailed check: one bit per kind of fault."""
    q_bad = ~np.isfinite(q).all(axis=-1)
    outside = ((q < robot.lower_limits - RANGE_MARGIN_RAD) | (q > robot.upper_limits + RANGE_MARGIN_RAD)).any(
        axis=-1
    )
    p_bad = ~np.isfinite(p_d).all(axis=-1) | (np.abs(p_d) > MAX_POSITION_M).any(axis=-1)
    RtR = np.swapaxes(R_d, -1, -2) @ R_d
    R_bad = ~np.isfinite(R_d).all(axis=(-2, -1)) | (np.abs(RtR - np.eye(3)).max(axis=(-2, -1)) > ROTATION_TOLERANCE)
    R_bad |= ~(np.linalg.det(np.where(np.isfinite(R_d), R_d, 0.0)) > 0)
    v_nonfinite = ~np.isfinite(v_d).all(axis=-1)
    v_absurd = (np.linalg.norm(v_d[..., :3], axis=-1) > MAX_LINEAR_SPEED_M_S) | (
        np.linalg.norm(v_d[..., 3:], axis=-1) > MAX_ANGULAR_SPEED_RAD_S
    )
    bits = FAULT_NAMES
    code = (
        q_bad * bits["joint_positions_not_finite"]
        + (outside & ~q_bad) * bits["joint_positions_out_of_range"]
        + p_bad * bits["desired_position_invalid"]
        + R_bad * bits["desired_orientation_invalid"]
        + v_nonfinite * bits["desired_velocity_not_finite"]
        + (v_absurd & ~v_nonfinite) * bits["desired_velocity_absurd"]
    )
    return np.asarray(code, dtype=np.int64)
