"""The joint servos of the plant, at the increment interface: ideal, a first-order lag, or a delay.

Every model ends in :func:`irb_drake.control.saturation.saturate_increments`,
the paper's speed and range limits.  With ``q`` the measured angles and
``dq`` the increment the controller sends at sample k:

* ideal: the applied increment is ``sat(dq[k])``, so ``q[k+1] = q[k] + sat(dq[k])``;
* first order, time constant tau: the setpoint ``r`` accumulates the
  increments, ``r[k+1] = r[k] + dq[k]``, and each joint follows it as
  ``tau qdot + q = r`` with ``r`` held over the period, whose exact solution
  applies ``sat((1 - exp(-T / tau)) (r[k+1] - q[k]))``;
* delay of D periods: the applied increment is ``sat(dq[k - D])`` (zero for
  k < D), the commands waiting in a queue of D increments.

The servo's state beyond ``q`` is what its model needs: the setpoint ``r`` (n) of the lag, starting at
``q0``; the queue (D n) of the delay, starting empty (zero); nothing for the ideal servo.
"""

from __future__ import annotations

import math

from numba import njit

from irb_drake.control.linalg import copy_into
from irb_drake.control.saturation import saturate_increments

# --- settings (irb_drake.io.servo_spec.ServoSpec.settings) ---
MODEL = 0
"""0 ideal, 1 first order, 2 delay (the order of irb_drake.io.servo_spec.SERVO_MODELS)."""
TIME_CONSTANT = 1
"""tau [s] of the first-order lag."""
DELAY = 2
"""D [periods] of the delay."""
SETTINGS_SIZE = 3
IDEAL, FIRST_ORDER, DELAYED = 0, 1, 2


def state_size(n: int, model: int, delay_periods: int) -> int:
    """Length of the servo state beyond ``q``: the setpoint (n) of the lag, the queue (D n) of the delay."""
    return n if model == FIRST_ORDER else n * delay_periods if model == DELAYED else 0


@njit(cache=True)
def initial_servo_state(q0, settings, state):
    """The servo state at the start: the lag's setpoint at ``q0``, the delay's queue empty (zero)."""
    if int(settings[MODEL]) == FIRST_ORDER:
        copy_into(state, q0)
    else:
        state[:] = 0.0


@njit(cache=True)
def servo_step(q, dq, settings, state, period_s, lower, upper, speed, applied, saturated, clamped):
    """The increment the servos apply this period, into ``applied`` (with the limit flags), updating ``state``."""
    model = int(settings[MODEL])
    n = q.shape[0]
    if model == FIRST_ORDER:
        gain = 1.0 - math.exp(-period_s / settings[TIME_CONSTANT])
        for i in range(n):
            state[i] += dq[i]
            applied[i] = gain * (state[i] - q[i])
        saturate_increments(q, applied.copy(), period_s, lower, upper, speed, applied, saturated, clamped)
    elif model == DELAYED:
        depth = int(settings[DELAY])
        due = state[0:n].copy()
        for k in range(depth - 1):
            copy_into(state[k * n : (k + 1) * n], state[(k + 1) * n : (k + 2) * n])
        copy_into(state[(depth - 1) * n : depth * n], dq)
        saturate_increments(q, due, period_s, lower, upper, speed, applied, saturated, clamped)
    else:
        saturate_increments(q, dq, period_s, lower, upper, speed, applied, saturated, clamped)
