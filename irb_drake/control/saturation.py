"""Joint increment limits: the speed limit per period and the joint range.

The servo applies them to what it is commanded; the controller applies the same
function to what it commands, so no over-limit increment ever leaves it.
"""

from __future__ import annotations

import cython

#: A joint counts as speed-saturated when its increment is within this relative
#: margin of the limit, so a command the controller already limited still shows.
SATURATION_TOLERANCE = 1e-9


_SATURATION_TOLERANCE = cython.declare(cython.double, SATURATION_TOLERANCE)


def saturate_joint(q, dq, max_step, lower, upper):
    """One joint's increment ``dq`` at angle ``q``, limited to ``|dq| <= max_step`` and the range
    ``[lower, upper]``: ``(increment, speed_saturated, range_clamped)``.

    The flags say where a limit is met: at or beyond it, so that an increment already cut back to a
    limit still shows.  A joint outside its range (which only bad input can cause) may stay or move
    back, never further out.
    """
    speed_saturated: cython.bint = abs(dq) >= max_step * (1.0 - _SATURATION_TOLERANCE)
    step = min(max(dq, -max_step), max_step)
    low = min(lower, q)
    high = max(upper, q)
    target = q + step
    if target < low or target > high:
        step = min(max(target, low), high) - q
    range_clamped: cython.bint = target <= low or target >= high
    return step, speed_saturated, range_clamped


def saturate_increments(q, dq, period_s, limits, dq_out, speed_saturated, range_clamped):
    """Limit increments ``dq`` at joint angles ``q`` to ``|dq| <= qdot_max T`` and the range of ``limits`` (a
    :class:`~irb_drake.model.joint_limits.JointLimits`), into ``dq_out``
    (:func:`saturate_joint` for each joint).

    ``speed_saturated`` and ``range_clamped`` (per joint, 1 or 0: boolean arrays viewed as ``uint8``) say
    where a limit is met.  ``dq_out`` may be ``dq`` itself.
    """
    i: cython.Py_ssize_t
    for i in range(q.shape[0]):
        dq_out[i], speed_saturated[i], range_clamped[i] = saturate_joint(
            q[i], dq[i], limits.speed_rad_s[i] * period_s, limits.lower_rad[i], limits.upper_rad[i]
        )
