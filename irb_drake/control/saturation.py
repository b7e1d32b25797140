"""Joint increment limits: the speed limit per period and the joint range.

The servo applies them to what it is commanded; the controller applies the same
function to what it commands, so no over-limit increment ever leaves it.
"""

from __future__ import annotations

from numba import njit

#: A joint counts as speed-saturated when its increment is within this relative
#: margin of the limit, so a command the controller already limited still shows.
SATURATION_TOLERANCE = 1e-9


@njit(cache=True)
def saturate_increments(q, dq, period_s, lower, upper, speed, dq_out, speed_saturated, range_clamped):
    """Limit increments ``dq`` at joint angles ``q`` to ``|dq| <= qdot_max T`` and the range, into ``dq_out``.

    ``speed_saturated`` and ``range_clamped`` (booleans per joint) say where a limit is met: at or
    beyond it, so that an increment already cut back to a limit still shows.  A joint outside its
    range (which only bad input can cause) may stay or move back, never further out.
    """
    for i in range(q.shape[0]):
        max_step = speed[i] * period_s
        step = dq[i]
        speed_saturated[i] = abs(step) >= max_step * (1.0 - SATURATION_TOLERANCE)
        step = min(max(step, -max_step), max_step)
        low = min(lower[i], q[i])
        high = max(upper[i], q[i])
        target = q[i] + step
        if target < low or target > high:
            step = min(max(target, low), high) - q[i]
        range_clamped[i] = target <= low or target >= high
        dq_out[i] = step
