"""Whether a controller is tracking its target, from one cycle to the next: the status of the drop-in.

Drake's integrator reports ``DifferentialInverseKinematicsStatus`` and logs "stuck" when its QP must scale the
task velocity down; this controller never refuses a task, so what a user needs to know is whether the end
effector still closes on its target.  The status, in order of precedence:

* ``FAULT``: the cycle refused its inputs (a non-finite or absurd measurement or target: its fault bit mask,
  :mod:`irb_drake.control.faults`, is not 0) and held still;
* ``STALLED``: the target has held still (it moves less than one tolerance per :data:`STALL_TIME_S`), and for
  :data:`STALL_TIME_S` the pose error has stayed above the tolerance (:data:`POSITION_TOLERANCE_M`,
  :data:`ORIENTATION_TOLERANCE_RAD`) and has not shrunk by :data:`PROGRESS_FRACTION`.  An arm that lags behind
  a moving target is not stalled: the time counts from when the target comes to rest;
* ``AT_JOINT_LIMIT``: a joint's increment was limited this cycle (its speed limit or its range);
* ``SINGULAR_REGION``: ``sigma6_hat < epsilon``: the damping is on;
* ``TRACKING``: none of these.

The stall detector's state is three values (:data:`STALL_STATE_SIZE`): the smallest error seen since the last
progress (in tolerances, :func:`error_in_tolerances`), the time since then [s], and 1 while stalled.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from irb_drake.control.feedback import spatial_within
from irb_drake.loop.tolerances import (
    ORIENTATION_TOLERANCE_RAD,
    POSITION_TOLERANCE_M,
    REST_RATE_RAD_S,
    REST_SPEED_M_S,
    STALL_TIME_S,
)

#: The error must shrink by this fraction of itself to count as progress.
PROGRESS_FRACTION = 0.01
STALL_STATE_SIZE = 3


class IKStatus(IntEnum):
    """The drop-in's ``status`` port, as a number."""

    TRACKING = 0
    SINGULAR_REGION = 1
    AT_JOINT_LIMIT = 2
    STALLED = 3
    FAULT = 4


def error_in_tolerances(pose_error: np.ndarray) -> float:
    """The larger of ``|e_t| / POSITION_TOLERANCE_M`` and ``|e_o| / ORIENTATION_TOLERANCE_RAD``: below 1, the
    target is reached."""
    e = np.asarray(pose_error, dtype=float)
    return max(
        float(np.linalg.norm(e[:3])) / POSITION_TOLERANCE_M, float(np.linalg.norm(e[3:6])) / ORIENTATION_TOLERANCE_RAD
    )


def start_stall_state() -> np.ndarray:
    return np.array([np.inf, 0.0, 0.0])


def target_at_rest(v_d: np.ndarray) -> bool:
    """Whether the desired spatial velocity ``v_d`` (6,) [m/s; rad/s] is that of a target at rest
    (:data:`REST_SPEED_M_S`, :data:`REST_RATE_RAD_S`)."""
    return bool(spatial_within(np.asarray(v_d, dtype=float), REST_SPEED_M_S, REST_RATE_RAD_S))


def next_stall_state(state: np.ndarray, pose_error: np.ndarray, v_d: np.ndarray, period_s: float) -> np.ndarray:
    """The stall detector one period on, after a cycle with this ``pose_error`` (6,) toward a target moving at
    ``v_d`` (6,)."""
    best, waited, _ = state
    error = error_in_tolerances(pose_error)
    if error <= 1.0 or error < best * (1.0 - PROGRESS_FRACTION) or not target_at_rest(v_d):
        return np.array([error, 0.0, 0.0])
    waited += period_s
    return np.array([best, waited, 1.0 if waited >= STALL_TIME_S else 0.0])


def status_of(stall_state: np.ndarray, fault: int, limited: np.ndarray, sigma6_hat: float, epsilon: float) -> IKStatus:
    """The status after a cycle: its stall detector's state, its fault bit mask, its ``command_limited`` flags (n,)
    and the estimate."""
    if fault != 0:
        return IKStatus.FAULT
    if stall_state[2] > 0.5:
        return IKStatus.STALLED
    if np.any(np.asarray(limited) > 0.5):
        return IKStatus.AT_JOINT_LIMIT
    if sigma6_hat < epsilon:
        return IKStatus.SINGULAR_REGION
    return IKStatus.TRACKING
