"""The search for a study run's line through a singular configuration of the IRb 2000, compiled.

A run of :mod:`irb_drake.montecarlo.trajectories` draws its attempts a block at a time (for each attempt: a
configuration inside the joint ranges, a direction, a half length and an order of the durations), and
:func:`first_feasible_line` tries them in turn without Python: it puts the configuration on the kind's singular
sets, runs the line through its end-effector position at its orientation, solves the inverse kinematics of the
line's ends on the branch of the singular configuration, and takes the first duration that keeps the speeds under
their bounds (:func:`line_timing_index`).
"""

from __future__ import annotations

import cython
import numpy as np
from cython.cimports.irb_drake.libm import fabs, isnan, sqrt
from cython.cimports.irb_drake.model.inverse_kinematics import closed_form_inverse
from cython.cimports.irb_drake.model.kinematics import closed_form_kinematics, shoulder_singular_angle
from cython.cimports.irb_drake.motion.blended_line import cruise_speed_m_s

#: The singular sets a kind's configuration lies on, as bits (a kind of ``"wrist+shoulder"`` has both).
KIND_BITS = {"wrist": 1, "shoulder": 2, "reach": 4}
#: What :func:`first_feasible_line` writes into its ``line`` output, at these offsets: the singular configuration
#: (6) [rad], the start (6) [rad], the line's increment (3) [m], the duration [s], the blend [s], and 1.0 when the
#: line's end is reachable within the ranges, else 0.0.
LINE_Q_SINGULAR, LINE_START, LINE_DP, LINE_DURATION, LINE_BLEND, LINE_END_REACHABLE = 0, 6, 12, 15, 16, 17
LINE_SIZE = 18

_WRIST_BIT = cython.declare(cython.int, KIND_BITS["wrist"])
_SHOULDER_BIT = cython.declare(cython.int, KIND_BITS["shoulder"])
_REACH_BIT = cython.declare(cython.int, KIND_BITS["reach"])
_Q_SINGULAR = cython.declare(cython.Py_ssize_t, LINE_Q_SINGULAR)
_START = cython.declare(cython.Py_ssize_t, LINE_START)
_DP = cython.declare(cython.Py_ssize_t, LINE_DP)
_DURATION = cython.declare(cython.Py_ssize_t, LINE_DURATION)
_BLEND = cython.declare(cython.Py_ssize_t, LINE_BLEND)
_END_REACHABLE = cython.declare(cython.Py_ssize_t, LINE_END_REACHABLE)


def line_timing_index(
    order, travel_rad, dp_m, speed_limits_rad_s, grid_s, blend_fraction, mean_speed_fraction, max_speed_m_s
):
    """The first index ``i`` of ``order`` whose duration ``grid_s[i]``, with the blend ``blend_fraction`` of it,
    keeps every mean joint speed ``travel_rad / duration`` under ``mean_speed_fraction`` of its limit and the line
    ``dp_m``'s cruise speed under ``max_speed_m_s``; -1 where none does."""
    o: cython.Py_ssize_t
    j: cython.Py_ssize_t
    i: cython.Py_ssize_t
    fast: cython.bint
    for o in range(order.shape[0]):
        i = order[o]
        duration = grid_s[i]
        fast = False
        for j in range(travel_rad.shape[0]):
            if travel_rad[j] / duration > mean_speed_fraction * speed_limits_rad_s[j]:
                fast = True
        if fast or cruise_speed_m_s(dp_m, duration, blend_fraction * duration) > max_speed_m_s:
            continue
        return i
    return -1


def _within(q, lower, upper, margin):
    j: cython.Py_ssize_t
    for j in range(q.shape[0]):
        if q[j] < lower[j] + margin or q[j] > upper[j] - margin:
            return False
    return True


def _line_search(
    kind,
    q_draws,
    directions,
    half_lengths,
    orders,
    geometry,
    lower,
    upper,
    speed_limits,
    grid_s,
    margin_rad,
    max_branch_rad,
    blend_fraction,
    mean_speed_fraction,
    max_speed_m_s,
    line,
    q_s,
    p,
    R,
    J,
    p_wc,
    target,
    end,
    travel,
    dp,
):
    """:func:`first_feasible_line`, in the work arrays ``q_s`` ... ``dp``."""
    a: cython.Py_ssize_t
    j: cython.Py_ssize_t
    start: cython.double[:] = line[_START : _START + 6]
    for a in range(q_draws.shape[0]):
        for j in range(6):
            q_s[j] = q_draws[a, j]
        if kind & _WRIST_BIT:
            q_s[4] = 0.0
        if kind & _REACH_BIT:
            q_s[2] = upper[2]
        if kind & _SHOULDER_BIT:
            q2 = shoulder_singular_angle(q_s[2], geometry, lower[1], upper[1])
            if isnan(q2) or q2 < lower[1] + margin_rad or q2 > upper[1] - margin_rad:
                continue
            q_s[1] = q2
        closed_form_kinematics(q_s, geometry, p, R, J, p_wc)
        norm = sqrt(directions[a, 0] ** 2 + directions[a, 1] ** 2 + directions[a, 2] ** 2)
        for j in range(3):
            dp[j] = half_lengths[a] * directions[a, j] / norm  # half the line, for now
            target[j] = p[j] - dp[j]
        if closed_form_inverse(target, R, q_s, geometry, lower, upper, start) != 0:
            continue
        if not _within(start, lower, upper, margin_rad):
            continue
        far: cython.bint = False
        for j in range(6):
            if fabs(start[j] - q_s[j]) > max_branch_rad:
                far = True
        if far:
            continue
        for j in range(3):
            target[j] = p[j] + dp[j]
            dp[j] = 2 * dp[j]
        end_reachable: cython.bint = closed_form_inverse(target, R, q_s, geometry, lower, upper, end) == 0
        for j in range(6):
            travel[j] = fabs(end[j] - start[j]) if end_reachable else 2 * fabs(q_s[j] - start[j])
        i = line_timing_index(
            orders[a], travel, dp, speed_limits, grid_s, blend_fraction, mean_speed_fraction, max_speed_m_s
        )
        if i < 0:
            continue
        for j in range(6):
            line[_Q_SINGULAR + j] = q_s[j]
        for j in range(3):
            line[_DP + j] = dp[j]
        line[_DURATION] = grid_s[i]
        line[_BLEND] = blend_fraction * grid_s[i]
        line[_END_REACHABLE] = 1.0 if end_reachable else 0.0
        return a
    return -1


def first_feasible_line(
    kind: int,
    q_draws,
    directions,
    half_lengths,
    orders,
    geometry,
    lower,
    upper,
    speed_limits,
    grid_s,
    margin_rad: float,
    max_branch_rad: float,
    blend_fraction: float,
    mean_speed_fraction: float,
    max_speed_m_s: float,
    line,
) -> int:
    """The first of a block of attempts that makes a feasible line; -1 where none does.

    Attempt ``a`` has the configuration ``q_draws[a]`` (6,) [rad], put on the singular sets of ``kind``
    (:data:`KIND_BITS`: joint 5 at 0, joint 2 at the shoulder's root for joint 3, joint 3 at its upper limit), the
    direction ``directions[a]`` (3,), the half length ``half_lengths[a]`` [m] and the order ``orders[a]`` of the
    durations ``grid_s``.  It fails where the shoulder's root lies within ``margin_rad`` of joint 2's range, where
    the line's start has no solution, or one within ``margin_rad`` of the ranges, or one more than
    ``max_branch_rad`` from the singular configuration in a joint, and where no duration keeps the speeds under
    their bounds (:func:`line_timing_index`; the travel is to the end's solution, or twice to the singular
    configuration where the end is out of reach).  The feasible line is written into ``line`` (:data:`LINE_SIZE`).
    """
    q_s, p, R, J, p_wc = np.empty(6), np.empty(3), np.empty((3, 3)), np.empty((6, 6)), np.empty(3)
    target, end, travel, dp = np.empty(3), np.empty(6), np.empty(6), np.empty(3)
    return _line_search(
        kind,
        q_draws,
        directions,
        half_lengths,
        orders,
        geometry,
        lower,
        upper,
        speed_limits,
        grid_s,
        margin_rad,
        max_branch_rad,
        blend_fraction,
        mean_speed_fraction,
        max_speed_m_s,
        line,
        q_s,
        p,
        R,
        J,
        p_wc,
        target,
        end,
        travel,
        dp,
    )
