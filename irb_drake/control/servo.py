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

import cython
import numpy as np
from cython.cimports.irb_drake.control.linalg import copy_into
from cython.cimports.irb_drake.control.saturation import saturate_increments
from cython.cimports.irb_drake.libm import exp

# --- settings (irb_drake.io.servo_spec.ServoSpec.settings) ---
MODEL = 0
"""0 ideal, 1 first order, 2 delay (the order of irb_drake.io.servo_spec.SERVO_MODELS)."""
TIME_CONSTANT = 1
"""tau [s] of the first-order lag."""
DELAY = 2
"""D [periods] of the delay."""
SETTINGS_SIZE = 3
IDEAL, FIRST_ORDER, DELAYED = 0, 1, 2
# the same values, as C constants of the compiled servo
_MODEL = cython.declare(cython.Py_ssize_t, MODEL)
_TIME_CONSTANT = cython.declare(cython.Py_ssize_t, TIME_CONSTANT)
_DELAY = cython.declare(cython.Py_ssize_t, DELAY)
_FIRST_ORDER = cython.declare(cython.int, FIRST_ORDER)
_DELAYED = cython.declare(cython.int, DELAYED)


def state_size(n: int, model: int, delay_periods: int) -> int:
    """Length of the servo state beyond ``q``: the setpoint (n) of the lag, the queue (D n) of the delay."""
    return n if model == FIRST_ORDER else n * delay_periods if model == DELAYED else 0


def initial_servo_state(q0, settings, state):
    """The servo state at the start: the lag's setpoint at ``q0``, the delay's queue empty (zero)."""
    i: cython.Py_ssize_t
    if cython.cast(cython.int, settings[_MODEL]) == _FIRST_ORDER:
        copy_into(state, q0)
    else:
        for i in range(state.shape[0]):
            state[i] = 0.0


def servo_step(q, dq, settings, state, period_s, limits, applied, saturated, clamped):
    """The increment the servos apply this period, within ``limits``, into ``applied`` (with the limit flags,
    ``uint8`` views of boolean arrays), updating ``state``."""
    i: cython.Py_ssize_t
    k: cython.Py_ssize_t
    model = cython.cast(cython.int, settings[_MODEL])
    n = q.shape[0]
    if model == _FIRST_ORDER:
        gain = 1.0 - exp(-period_s / settings[_TIME_CONSTANT])
        for i in range(n):
            state[i] += dq[i]
            applied[i] = gain * (state[i] - q[i])
        saturate_increments(q, applied, period_s, limits, applied, saturated, clamped)
    elif model == _DELAYED:
        depth = cython.cast(cython.Py_ssize_t, settings[_DELAY])
        # the increment due now is the queue's head; then the queue moves up and takes dq at its tail
        saturate_increments(q, state[0:n], period_s, limits, applied, saturated, clamped)
        for k in range(depth - 1):
            copy_into(state[k * n : (k + 1) * n], state[(k + 1) * n : (k + 2) * n])
        copy_into(state[(depth - 1) * n : depth * n], dq)
    else:
        saturate_increments(q, dq, period_s, limits, applied, saturated, clamped)


@cython.cclass
class BoundServo:
    """:func:`servo_step` with its constant arguments bound once: the servo's settings, the period and the
    limits; :meth:`step` takes what changes from period to period (as a LeafSystem calls it)."""

    def __init__(self, settings, period_s, limits):
        self.settings = np.array(settings, dtype=float)
        self.period_s = period_s
        self.limits = limits

    def step(self, q, dq, state, applied, saturated, clamped):
        """:func:`servo_step` at ``q`` for the increment ``dq``."""
        servo_step(q, dq, self.settings, state, self.period_s, self.limits, applied, saturated, clamped)
