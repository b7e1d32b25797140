"""The input fault gate: non-finite or absurd values at the controller's inputs.

:func:`input_fault` returns a bit mask (0 = inputs fine).  While a fault is
present the cycle commands zero increments, holds its estimate and reports the
mask; the run's summary lists the faulted intervals.
"""

from __future__ import annotations

import cython
import numpy as np
from cython.cimports.irb_drake.libm import isfinite, isnan, sqrt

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
#: A desired position farther than this from the base is absurd [m] (the IRb 2000 reaches about 1.7 m).
MAX_POSITION_M = 100.0
#: Desired linear and angular speeds above these are absurd [m/s], [rad/s].
MAX_LINEAR_SPEED_M_S = 10.0
MAX_ANGULAR_SPEED_RAD_S = 50.0
#: A desired orientation whose R^T R differs from I by more than this is not a rotation.
ROTATION_TOLERANCE = 1e-6

# the same values, as C constants of the compiled gate
_Q_NOT_FINITE = cython.declare(cython.int, FAULT_NAMES["joint_positions_not_finite"])
_Q_OUT_OF_RANGE = cython.declare(cython.int, FAULT_NAMES["joint_positions_out_of_range"])
_P_INVALID = cython.declare(cython.int, FAULT_NAMES["desired_position_invalid"])
_R_INVALID = cython.declare(cython.int, FAULT_NAMES["desired_orientation_invalid"])
_V_NOT_FINITE = cython.declare(cython.int, FAULT_NAMES["desired_velocity_not_finite"])
_V_ABSURD = cython.declare(cython.int, FAULT_NAMES["desired_velocity_absurd"])
_RANGE_MARGIN = cython.declare(cython.double, RANGE_MARGIN_RAD)
_MAX_POSITION = cython.declare(cython.double, MAX_POSITION_M)
_MAX_LINEAR = cython.declare(cython.double, MAX_LINEAR_SPEED_M_S)
_MAX_ANGULAR = cython.declare(cython.double, MAX_ANGULAR_SPEED_RAD_S)
_ROTATION_TOLERANCE = cython.declare(cython.double, ROTATION_TOLERANCE)


def fault_names(code: int) -> list[str]:
    """The names of the flags set in ``code``."""
    return [name for name, bit in FAULT_NAMES.items() if int(code) & bit]


def joint_positions_fault(q, limits):
    """The joint-position bits of the mask: non-finite, or beyond a range of ``limits`` (a
    :class:`~irb_drake.model.joint_limits.JointLimits`) by more than the margin."""
    i: cython.Py_ssize_t
    finite = True
    outside = False
    for i in range(q.shape[0]):
        if not isfinite(q[i]):
            finite = False
        elif q[i] < limits.lower_rad[i] - _RANGE_MARGIN or q[i] > limits.upper_rad[i] + _RANGE_MARGIN:
            outside = True
    if not finite:
        return _Q_NOT_FINITE
    return _Q_OUT_OF_RANGE if outside else 0


def _rotation_fault(R):
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    for i in range(3):
        for j in range(3):  # a rotation's entries lie in [-1, 1]: checked before any product can overflow
            if not (isfinite(R[i, j]) and abs(R[i, j]) <= 1.0 + _ROTATION_TOLERANCE):
                return _R_INVALID
    for i in range(3):
        for j in range(3):
            t = R[0, i] * R[0, j] + R[1, i] * R[1, j] + R[2, i] * R[2, j]
            if abs(t - (1.0 if i == j else 0.0)) > _ROTATION_TOLERANCE:
                return _R_INVALID
    det = (
        R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1])
        - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
        + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0])
    )
    return 0 if det > 0.0 else _R_INVALID


def input_fault(q, p_d, R_d, v_d, limits):
    """The bit mask of :data:`FAULT_NAMES` for one set of controller inputs, for an arm of ``limits``."""
    i: cython.Py_ssize_t
    code = joint_positions_fault(q, limits)
    for i in range(3):
        if not (isfinite(p_d[i]) and abs(p_d[i]) <= _MAX_POSITION):
            code |= _P_INVALID
    code |= _rotation_fault(R_d)
    finite = True
    for i in range(6):
        if not isfinite(v_d[i]):
            finite = False
    if not finite:
        return code | _V_NOT_FINITE
    for i in range(3):  # one component beyond the limit already is: checked before squaring can overflow
        if abs(v_d[i]) > _MAX_LINEAR or abs(v_d[3 + i]) > _MAX_ANGULAR:
            return code | _V_ABSURD
    linear = sqrt(v_d[0] ** 2 + v_d[1] ** 2 + v_d[2] ** 2)
    angular = sqrt(v_d[3] ** 2 + v_d[4] ** 2 + v_d[5] ** 2)
    if linear > _MAX_LINEAR or angular > _MAX_ANGULAR:
        code |= _V_ABSURD
    return code


def stand_in_positions(q, limits, q_out):
    """Joint angles the kinematics can be evaluated at when ``q`` is faulted: NaN -> 0, clipped to the range."""
    i: cython.Py_ssize_t
    for i in range(q.shape[0]):
        x = 0.0 if isnan(q[i]) else q[i]
        q_out[i] = min(max(x, limits.lower_rad[i]), limits.upper_rad[i])


def kinematics_point(q, limits, q_out):
    """Where the kinematics can be evaluated for ``q``, into ``q_out``: ``q`` itself, or its stand-in where the
    gate refuses it."""
    i: cython.Py_ssize_t
    if joint_positions_fault(q, limits) == 0:
        for i in range(q.shape[0]):
            q_out[i] = q[i]
    else:
        stand_in_positions(q, limits, q_out)


def input_fault_code(q_rad, p_d_m, R_d, v_d, limits) -> np.ndarray:
    """:func:`input_fault` over leading (run) dimensions, for an arm of ``limits``: ``q`` (..., n), ``p_d``
    (..., 3), ``R_d`` (..., 3, 3)."""
    q, p_d, R_d, v_d = (np.asarray(x, dtype=float) for x in (q_rad, p_d_m, R_d, v_d))
    shape = np.broadcast_shapes(q.shape[:-1], p_d.shape[:-1], R_d.shape[:-2], v_d.shape[:-1])
    q = np.broadcast_to(q, (*shape, q.shape[-1])).reshape(-1, q.shape[-1])
    p_d = np.broadcast_to(p_d, (*shape, 3)).reshape(-1, 3)
    R_d = np.broadcast_to(R_d, (*shape, 3, 3)).reshape(-1, 3, 3)
    v_d = np.broadcast_to(v_d, (*shape, 6)).reshape(-1, 6)
    codes = [input_fault(q[k], p_d[k], R_d[k], v_d[k], limits) for k in range(len(q))]
    return np.array(codes, dtype=np.int64).reshape(shape)
