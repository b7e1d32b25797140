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

import cython
import numpy as np
from cython.cimports.irb_drake.libm import sqrt


class PathSample(NamedTuple):
    s: np.ndarray  # path parameter in [0, 1]
    s_dot: np.ndarray  # [1/s]
    s_ddot: np.ndarray  # [1/s^2]


def path_parameter(t_s, duration_s, blend_s):
    """``(s, s_dot, s_ddot)`` at time ``t_s`` of the unit move (one sample).

    Requires ``0 < blend_s <= duration_s / 2``; before 0 the path is at its start and after
    ``duration_s`` at its end, at rest.
    """
    s: cython.double
    s_dot: cython.double
    s_ddot: cython.double
    T, tb = duration_s, blend_s
    cruise = 1.0 / (T - tb)
    accel = cruise / tb
    t_c = min(max(t_s, 0.0), T)
    if t_c < tb:
        s, s_dot, s_ddot = 0.5 * accel * t_c * t_c, accel * t_c, accel
    elif t_c > T - tb:
        s, s_dot, s_ddot = 1.0 - 0.5 * accel * (T - t_c) ** 2, accel * (T - t_c), -accel
    else:
        s, s_dot, s_ddot = cruise * (t_c - 0.5 * tb), cruise, 0.0
    if not (t_s >= 0.0 and t_s <= T):
        s_dot = 0.0
    if not (t_s > 0.0 and t_s < T):
        s_ddot = 0.0
    return s, s_dot, s_ddot


def desired_motion_at(t_s, p0_m, dp_m, duration_s, blend_s, p_out, v_out):
    """Desired position ``p_out`` (3,) [m] and spatial velocity ``v_out`` (6,) [m/s; rad/s] at ``t_s``.

    The angular part of the velocity is zero: the orientation is held constant.
    """
    i: cython.Py_ssize_t
    s, s_dot, _ = path_parameter(t_s, duration_s, blend_s)
    for i in range(3):
        p_out[i] = p0_m[i] + s * dp_m[i]
        v_out[i] = s_dot * dp_m[i]
        v_out[3 + i] = 0.0


def blend_profile(t_s, duration_s: float, blend_s: float) -> PathSample:
    """:func:`path_parameter` at each time of ``t_s`` (any shape)."""
    t = np.asarray(t_s, dtype=float)
    values = np.array([path_parameter(float(x), float(duration_s), float(blend_s)) for x in t.ravel()])
    values = values.reshape(*t.shape, 3)
    return PathSample(values[..., 0], values[..., 1], values[..., 2])


def cruise_speed_m_s(dp_m, duration_s, blend_s):
    """End-effector speed on the linear segment, ``|dp| / (T - tb)`` [m/s], of the line ``dp_m`` (3,) [m]."""
    return sqrt(dp_m[0] * dp_m[0] + dp_m[1] * dp_m[1] + dp_m[2] * dp_m[2]) / (duration_s - blend_s)


def desired_motion(t_s, p0_m: np.ndarray, dp_m: np.ndarray, duration_s: float, blend_s: float):
    """:func:`desired_motion_at` at each time of ``t_s``: position (..., 3) [m], velocity (..., 6)."""
    t = np.asarray(t_s, dtype=float)
    p0, dp = np.asarray(p0_m, dtype=float), np.asarray(dp_m, dtype=float)
    p, v = np.empty((t.size, 3)), np.empty((t.size, 6))
    for k, x in enumerate(t.ravel()):
        desired_motion_at(float(x), p0, dp, float(duration_s), float(blend_s), p[k], v[k])
    return p.reshape(*t.shape, 3), v.reshape(*t.shape, 6)
