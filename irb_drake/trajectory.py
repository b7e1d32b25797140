"""Cartesian path: linear segment with parabolic blends (paper Section V-B).

A position increment ``dp`` [m] over total time ``T`` [s] with blend time
``tb`` [s]: the path parameter ``s`` goes from 0 to 1 with constant
acceleration ``1/(tb (T - tb))`` for ``tb`` seconds, cruises at
``1/(T - tb)`` and decelerates symmetrically; the end effector moves along the
straight line ``p(t) = p0 + s(t) dp`` at cruise speed ``|dp|/(T - tb)``, with
constant orientation.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class PathSample(NamedTuple):
    s: np.ndarray  # path parameter in [0, 1]
    s_dot: np.ndarray  # [1/s]
    s_ddot: np.ndarray  # [1/s^2]


def blend_profile(t_s: np.ndarray, duration_s: float, blend_s: float) -> PathSample:
    """Linear segment with parabolic blends, normalised to a unit move.

    Requires ``0 < blend_s <= duration_s / 2``; before 0 the path is at its
    start and after ``duration_s`` at its end, at rest.  ``t_s``, ``duration_s``
    and ``blend_s`` broadcast (a batch of paths at one time, or one path at many).
    """
    t = np.asarray(t_s, dtype=float)
    T, tb = np.asarray(duration_s, dtype=float), np.asarray(blend_s, dtype=float)
    cruise = 1.0 / (T - tb)
    accel = cruise / tb
    t_c = np.clip(t, 0.0, T)
    rising = t_c < tb
    falling = t_c > T - tb
    s = np.where(rising, 0.5 * accel * t_c**2, cruise * (t_c - 0.5 * tb))
    s = np.where(falling, 1.0 - 0.5 * accel * (T - t_c) ** 2, s)
    s_dot = np.where(rising, accel * t_c, np.where(falling, accel * (T - t_c), cruise))
    moving = (t >= 0.0) & (t <= T)
    s_dot = np.where(moving, s_dot, 0.0)
    s_ddot = np.where(rising, accel, np.where(falling, -accel, 0.0))
    s_ddot = np.where((t > 0.0) & (t < T), s_ddot, 0.0)
    return PathSample(s, s_dot, s_ddot)


def cruise_speed_m_s(dp_m: np.ndarray, duration_s: float, blend_s: float) -> float:
    """End-effector speed on the linear segment, ``|dp| / (T - tb)`` [m/s]."""
    return float(np.linalg.norm(dp_m)) / (duration_s - blend_s)


def desired_motion(
    t_s: np.ndarray, p0_m: np.ndarray, dp_m: np.ndarray, duration_s: float, blend_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """Desired position (..., 3) [m] and spatial velocity (..., 6) [m/s; rad/s] at ``t``.

    The angular part of the velocity is zero: the orientation is held constant.
    """
    sample = blend_profile(t_s, duration_s, blend_s)
    dp = np.asarray(dp_m, dtype=float)
    p = np.asarray(p0_m, dtype=float) + sample.s[..., None] * dp
    v = np.concatenate([sample.s_dot[..., None] * dp, np.zeros((*sample.s_dot.shape, 3))], axis=-1)
    return p, v
