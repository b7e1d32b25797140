"""The control cycle of :func:`irb_drake.ik_cycle.ik_cycle`, compiled: what a real-time controller runs.

The paper ran its controller as C code on a 25 MHz Motorola 68040 (Section
IV): direct kinematics and Jacobian, ``J^T v`` and ``J^T J + lambda^2 I``,
a Cholesky factorisation (Golub and Van Loan, algorithm 4.2.2) and triangular
solves (algorithms 3.1.1 and 3.1.2), reused by both singular-value estimates.
This module is that program, written with scalar loops and compiled by Numba,
so that its cost per cycle can be measured; the numpy functions of the package
remain the reference, and tests hold this kernel equal to them to 1e-12.

Import it only where speed matters: the first call compiles the kernel (about
10 s on a small machine; then cached on disk, ``NUMBA_CACHE_DIR`` or beside this
file), and says so on standard error while it does (:func:`compile_notice`).  :func:`compiled_ik_cycle` is a drop-in
replacement of ``ik_cycle`` for one run (not a batch).
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TextIO

import numpy as np
from numba import njit

from .estimator import SingularValueEstimate
from .faults import (
    FAULT_NAMES,
    MAX_ANGULAR_SPEED_RAD_S,
    MAX_LINEAR_SPEED_M_S,
    MAX_POSITION_M,
    RANGE_MARGIN_RAD,
    ROTATION_TOLERANCE,
)
from .ik_cycle import FALLBACK_DAMPING, RETRY_SPEED_RATIO, IKCycle
from .parameters import CycleSettings
from .robot import CONTROL_PERIOD_S, IRB2000, RobotTable
from .saturation import SATURATION_TOLERANCE

# The fault bits as module constants (the kernel reads globals as compile-time constants).
_Q_NOT_FINITE = FAULT_NAMES["joint_positions_not_finite"]
_Q_OUT_OF_RANGE = FAULT_NAMES["joint_positions_out_of_range"]
_P_INVALID = FAULT_NAMES["desired_position_invalid"]
_R_INVALID = FAULT_NAMES["desired_orientation_invalid"]
_V_NOT_FINITE = FAULT_NAMES["desired_velocity_not_finite"]
_V_ABSURD = FAULT_NAMES["desired_velocity_absurd"]

# Layout of the kernel's outputs.
_DQ, _QDOT, _E = slice(0, 6), slice(6, 12), slice(12, 18)
_LAMBDA, _W, _RHO, _CROSSED, _FALLBACK = 18, 19, 20, 21, 22
_LIMITED = slice(23, 29)
_FAULT = 29
OUTPUT_SIZE = 30


@njit(cache=True)
def _kinematics(q, a2, a3, d4, d6, p, R, J):
    """Closed-form pose and Jacobian (see irb_drake.kinematics), written into p, R, J."""
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s2, c2 = math.sin(q[1]), math.cos(q[1])
    s23, c23 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
    s4, c4 = math.sin(q[3]), math.cos(q[3])
    s5, c5 = math.sin(q[4]), math.cos(q[4])
    s6, c6 = math.sin(q[5]), math.cos(q[5])
    m = (c1, s1, 0.0)
    x3 = (c23 * s1, -c23 * c1, -s23)
    z4 = (s23 * s1, -s23 * c1, c23)
    z5 = (s4 * x3[0] - c4 * m[0], s4 * x3[1] - c4 * m[1], s4 * x3[2])
    r = a2 * s2 + a3 * c23 + d4 * s23
    h = a2 * c2 - a3 * s23 + d4 * c23
    wc = (r * s1, -r * c1, h)
    elbow = (a2 * s2 * s1, -a2 * s2 * c1, a2 * c2)
    w = (
        (c4 * c5 * c6 - s4 * s6, -c4 * c5 * s6 - s4 * c6, -c4 * s5),
        (s4 * c5 * c6 + c4 * s6, -s4 * c5 * s6 + c4 * c6, -s4 * s5),
        (s5 * c6, -s5 * s6, c5),
    )
    for i in range(3):
        for j in range(3):
            R[i, j] = x3[i] * w[0][j] + m[i] * w[1][j] + z4[i] * w[2][j]
    d = (d6 * R[0, 2], d6 * R[1, 2], d6 * R[2, 2])
    for i in range(3):
        p[i] = wc[i] + d[i]
    # columns [z_i x (p - o_i); z_i]: axes z_i in A, lever arms p - o_i in B (o_6 = p)
    A = np.empty((6, 3))
    B = np.zeros((6, 3))
    for i in range(3):
        A[0, i], A[1, i], A[2, i], A[3, i], A[4, i], A[5, i] = 0.0, m[i], m[i], z4[i], z5[i], R[i, 2]
        B[0, i], B[1, i], B[2, i], B[3, i], B[4, i] = p[i], p[i], p[i] - elbow[i], d[i], d[i]
    A[0, 2] = 1.0
    for j in range(6):
        J[0, j] = A[j, 1] * B[j, 2] - A[j, 2] * B[j, 1]
        J[1, j] = A[j, 2] * B[j, 0] - A[j, 0] * B[j, 2]
        J[2, j] = A[j, 0] * B[j, 1] - A[j, 1] * B[j, 0]
        J[3, j], J[4, j], J[5, j] = A[j, 0], A[j, 1], A[j, 2]


@njit(cache=True)
def _cholesky_upper(M, G):
    """G upper triangular with M = G^T G (Golub and Van Loan 4.2.2); False if M is not positive definite."""
    n = M.shape[0]
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= G[k, j] * G[k, j]
        if not s > 0.0:
            return False
        G[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            t = M[j, i]
            for k in range(j):
                t -= G[k, j] * G[k, i]
            G[j, i] = t / G[j, j]
        for i in range(j):
            G[j, i] = 0.0
    return True


@njit(cache=True)
def _cholesky_solve(G, b, x):
    """x with G^T G x = b: forward substitution with G^T, back substitution with G."""
    n = G.shape[0]
    for i in range(n):
        t = b[i]
        for k in range(i):
            t -= G[k, i] * x[k]
        x[i] = t / G[i, i]
    for i in range(n - 1, -1, -1):
        t = x[i]
        for k in range(i + 1, n):
            t -= G[i, k] * x[k]
        x[i] = t / G[i, i]


@njit(cache=True)
def _rayleigh(x, lambda2, v_out):
    norm = 0.0
    for i in range(6):
        norm += x[i] * x[i]
    norm = math.sqrt(norm)
    for i in range(6):
        v_out[i] = x[i] / norm
    return math.sqrt(max(1.0 / norm - lambda2, 0.0))


@njit(cache=True)
def _normal_matrix(J, v, lambda2, M, y):
    """M = J^T J + lambda^2 I (upper half mirrored) and y = J^T v."""
    for i in range(6):
        y[i] = 0.0
        for k in range(6):
            y[i] += J[k, i] * v[k]
        for j in range(i, 6):
            s = 0.0
            for k in range(6):
                s += J[k, i] * J[k, j]
            M[i, j] = s
            M[j, i] = s
        M[i, i] += lambda2


@njit(cache=True)
def _estimate_step(G, est, lambda2, track5, est_out):
    """One inverse-iteration step of both estimates from ``est`` into ``est_out``; True on a crossing."""
    x = np.empty(6)
    z = np.empty(6)
    _cholesky_solve(G, est[8:14], x)
    _cholesky_solve(G, est[2:8], z)
    v6 = np.empty(6)
    sigma6 = _rayleigh(x, lambda2, v6)
    v5 = est[2:8].copy()
    sigma5 = est[0]
    crossed = False
    if track5:
        dot = 0.0
        for i in range(6):
            dot += v6[i] * z[i]
        for i in range(6):
            z[i] -= dot * v6[i]
        sigma5 = _rayleigh(z, lambda2, v5)
        crossed = sigma5 < sigma6
    if crossed:
        est_out[0], est_out[1] = sigma6, sigma5
        est_out[2:8], est_out[8:14] = v6, v5
    else:
        est_out[0], est_out[1] = sigma5, sigma6
        est_out[2:8], est_out[8:14] = v5, v6
    return crossed


@njit(cache=True)
def _damping_law(sigma, eps, lam_max, constant):
    if constant:
        return lam_max * lam_max
    if sigma >= eps:
        return 0.0
    return (1.0 - (sigma / eps) ** 2) * lam_max * lam_max


@njit(cache=True)
def _input_fault(q, p_d, R_d, v_d, limits):
    """The bit mask of irb_drake.faults for one set of inputs."""
    code = 0
    finite = True
    outside = False
    for i in range(6):
        if not math.isfinite(q[i]):
            finite = False
        elif q[i] < limits[0, i] - RANGE_MARGIN_RAD or q[i] > limits[1, i] + RANGE_MARGIN_RAD:
            outside = True
    if not finite:
        code |= _Q_NOT_FINITE
    elif outside:
        code |= _Q_OUT_OF_RANGE
    for i in range(3):
        if not (math.isfinite(p_d[i]) and abs(p_d[i]) <= MAX_POSITION_M):
            code |= _P_INVALID
    r_ok = True
    for i in range(3):
        for j in range(3):
            if not math.isfinite(R_d[i, j]):
                r_ok = False
    if r_ok:
        for i in range(3):
            for j in range(3):
                t = R_d[0, i] * R_d[0, j] + R_d[1, i] * R_d[1, j] + R_d[2, i] * R_d[2, j]
                if abs(t - (1.0 if i == j else 0.0)) > ROTATION_TOLERANCE:
                    r_ok = False
        det = (
            R_d[0, 0] * (R_d[1, 1] * R_d[2, 2] - R_d[1, 2] * R_d[2, 1])
            - R_d[0, 1] * (R_d[1, 0] * R_d[2, 2] - R_d[1, 2] * R_d[2, 0])
            + R_d[0, 2] * (R_d[1, 0] * R_d[2, 1] - R_d[1, 1] * R_d[2, 0])
        )
        if not det > 0.0:
            r_ok = False
    if not r_ok:
        code |= _R_INVALID
    v_finite = True
    for i in range(6):
        if not math.isfinite(v_d[i]):
            v_finite = False
    if not v_finite:
        code |= _V_NOT_FINITE
    else:
        lin = math.sqrt(v_d[0] ** 2 + v_d[1] ** 2 + v_d[2] ** 2)
        ang = math.sqrt(v_d[3] ** 2 + v_d[4] ** 2 + v_d[5] ** 2)
        if lin > MAX_LINEAR_SPEED_M_S or ang > MAX_ANGULAR_SPEED_RAD_S:
            code |= _V_ABSURD
    return code


@njit(cache=True)
def cycle_kernel(q, p_d, R_d, v_d, est, settings, geometry, limits, period_s, est_out, out):
    """One control cycle.

    ``est`` / ``est_out``: [sigma5, sigma6, v5 (6), v6 (6)]; ``settings``:
    [epsilon, lambda_max, w_min, feedback_gain, track_sigma5, gain_shaping, constant_damping];
    ``geometry``: [a2, a3, d4, d6]; ``limits``: (3, 6) rows q_min, q_max,
    qdot_max; ``out``: see the module's output layout.
    """
    eps, lam_max, w_min, gain = settings[0], settings[1], settings[2], settings[3]
    track5, shaping, constant = settings[4] > 0.5, settings[5] > 0.5, settings[6] > 0.5
    # the laws of eqs. 24, 10 and 27 at the estimate held in the state
    sigma_hat = est[1]
    ratio2 = (sigma_hat / eps) ** 2
    w = w_min + (1.0 - w_min) * ratio2 if sigma_hat < eps else 1.0
    lambda2 = _damping_law(sigma_hat, eps, lam_max, constant)
    if not shaping:
        rho = 1.0
    elif sigma_hat <= eps:
        rho = 0.0
    elif sigma_hat >= 4.0 * eps:
        rho = 1.0
    else:
        rho = ((sigma_hat - eps) / (3.0 * eps)) ** 2
    out[_W] = w
    out[_RHO] = rho

    fault = _input_fault(q, p_d, R_d, v_d, limits)
    out[_FAULT] = fault
    if fault != 0:  # hold still, hold the estimate, zero errors
        out[_DQ] = 0.0
        out[_QDOT] = 0.0
        out[_E] = 0.0
        out[_LIMITED] = 0.0
        out[_LAMBDA] = math.sqrt(lambda2)
        out[_CROSSED] = 0.0
        out[_FALLBACK] = 0.0
        est_out[:] = est
        return
    p = np.empty(3)
    R = np.empty((3, 3))
    J = np.empty((6, 6))
    _kinematics(q, geometry[0], geometry[1], geometry[2], geometry[3], p, R, J)

    # n = z4 x z5 (columns 3 and 4 of the angular rows)
    n0 = J[4, 3] * J[5, 4] - J[5, 3] * J[4, 4]
    n1 = J[5, 3] * J[3, 4] - J[3, 3] * J[5, 4]
    n2 = J[3, 3] * J[4, 4] - J[4, 3] * J[3, 4]
    shrink = 1.0 - w
    for j in range(6):
        t = shrink * (n0 * J[3, j] + n1 * J[4, j] + n2 * J[5, j])
        J[3, j] -= t * n0
        J[4, j] -= t * n1
        J[5, j] -= t * n2

    # e = [p_d - p; 1/2 vee(R_d R^T - R R_d^T)], v = v_d + rho K e, vt = W v
    E = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            E[i, j] = R_d[i, 0] * R[j, 0] + R_d[i, 1] * R[j, 1] + R_d[i, 2] * R[j, 2]
    e = out[_E]
    for i in range(3):
        e[i] = p_d[i] - p[i]
    e[3] = 0.5 * (E[2, 1] - E[1, 2])
    e[4] = 0.5 * (E[0, 2] - E[2, 0])
    e[5] = 0.5 * (E[1, 0] - E[0, 1])
    v = np.empty(6)
    for i in range(6):
        v[i] = v_d[i] + rho * gain * e[i]
    t = shrink * (n0 * v[3] + n1 * v[4] + n2 * v[5])
    v[3] -= t * n0
    v[4] -= t * n1
    v[5] -= t * n2

    # (Jt^T Jt + lambda^2 I) qdot = Jt^T vt by Cholesky, and one inverse-iteration step sharing G
    M = np.empty((6, 6))
    y = np.empty(6)
    G = np.empty((6, 6))
    qdot = out[_QDOT]
    _normal_matrix(J, v, lambda2, M, y)
    ok = _cholesky_upper(M, G)
    fresh = np.empty(14)
    crossed = False
    too_fast = True
    if ok:
        _cholesky_solve(G, y, qdot)
        crossed = _estimate_step(G, est, lambda2, track5, fresh)
        too_fast = False
        for i in range(6):
            if not abs(qdot[i]) / limits[2, i] <= RETRY_SPEED_RATIO:
                too_fast = True
    # the fallback of irb_drake.ik_cycle: repeat with more damping
    fallback = (not ok) or (too_fast and _damping_law(fresh[1], eps, lam_max, constant) > lambda2)
    if fallback:
        floor = FALLBACK_DAMPING * FALLBACK_DAMPING
        if ok:
            lambda2 = max(_damping_law(fresh[1], eps, lam_max, constant), floor)
        else:
            lambda2 = max(lam_max * lam_max, floor)
        _normal_matrix(J, v, lambda2, M, y)
        if _cholesky_upper(M, G):
            _cholesky_solve(G, y, qdot)
        else:  # as numpy's solve: no solution, identity factor
            qdot[:] = 0.0
            G[:, :] = 0.0
            for i in range(6):
                G[i, i] = 1.0
        crossed_again = _estimate_step(G, fresh if ok else est, lambda2, track5, est_out)
        crossed = (crossed != crossed_again) if ok else crossed_again
    else:
        est_out[:] = fresh

    # the increment, within the speed limits and the joint range
    dq = out[_DQ]
    for i in range(6):
        step = qdot[i] * period_s
        max_step = limits[2, i] * period_s
        speed_sat = abs(step) >= max_step * (1.0 - SATURATION_TOLERANCE)
        step = min(max(step, -max_step), max_step)
        lower = min(limits[0, i], q[i])
        upper = max(limits[1, i], q[i])
        target = q[i] + step
        if target < lower or target > upper:
            step = min(max(target, lower), upper) - q[i]
        clamped = target <= lower or target >= upper
        dq[i] = step
        out[_LIMITED.start + i] = 1.0 if (speed_sat or clamped) else 0.0
    out[_LAMBDA] = math.sqrt(lambda2)
    out[_CROSSED] = 1.0 if crossed else 0.0
    out[_FALLBACK] = 1.0 if fallback else 0.0


_ARGUMENTS: dict[tuple, tuple[np.ndarray, ...]] = {}


def _cached_arguments(settings: CycleSettings, robot: RobotTable) -> tuple[np.ndarray, ...]:
    key = (*(float(x) for x in settings), id(robot))
    if key not in _ARGUMENTS:
        _ARGUMENTS[key] = kernel_arguments(settings, robot)
    return _ARGUMENTS[key]


def kernel_arguments(settings: CycleSettings, robot: RobotTable = IRB2000) -> tuple[np.ndarray, ...]:
    """The constant arrays of :func:`cycle_kernel`: settings, geometry, limits.

    The ``"svd"`` estimator (a baseline) is not compiled.
    """
    if np.any(settings.exact_svd):
        raise ValueError("the compiled cycle runs the on-line estimators only (estimator 'one' or 'two')")
    packed = np.array(
        [
            settings.epsilon,
            settings.lambda_max,
            settings.w_min,
            settings.feedback_gain,
            float(settings.track_sigma5),
            float(settings.gain_shaping),
            float(settings.constant_damping),
        ],
        dtype=float,
    )
    geometry = np.array([robot.a2_m, robot.a3_m, robot.d4_m, robot.d6_m])
    limits = np.stack([robot.lower_limits, robot.upper_limits, robot.speed_limits])
    return packed, geometry, limits


#: A first call that takes longer than this [s] is compiling: it is announced.
COMPILE_NOTICE_AFTER_S = 0.5
_kernel_ready = False


@contextmanager
def compile_notice(what: str, stream: TextIO | None = None, after_s: float = COMPILE_NOTICE_AFTER_S) -> Iterator[None]:
    """Say on one line of ``stream`` (standard error) that ``what`` is compiling, and how long it took.

    Nothing is printed when the block ends within ``after_s`` (the compiled code came from the disk cache).
    """
    stream = stream or sys.stderr
    start = time.perf_counter()
    printed = threading.Event()

    def announce() -> None:
        stream.write(f"numba: compiling {what} (once; cached on disk for later runs) ...")
        stream.flush()
        printed.set()

    timer = threading.Timer(after_s, announce)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        timer.join()
        if printed.is_set():
            stream.write(f" done in {time.perf_counter() - start:.1f} s\n")
            stream.flush()


def compiled_ik_cycle(
    q_rad: np.ndarray,
    p_d_m: np.ndarray,
    R_d: np.ndarray,
    v_d: np.ndarray,
    estimate: SingularValueEstimate,
    settings: CycleSettings,
    *,
    period_s: float = CONTROL_PERIOD_S,
    robot: RobotTable = IRB2000,
) -> IKCycle:
    """:func:`irb_drake.ik_cycle.ik_cycle` for one run, through the compiled kernel."""
    packed, geometry, limits = _cached_arguments(settings, robot)
    global _kernel_ready
    est_out = np.empty(14)
    out = np.empty(OUTPUT_SIZE)
    args = (
        np.ascontiguousarray(q_rad, dtype=float),
        np.ascontiguousarray(p_d_m, dtype=float),
        np.ascontiguousarray(R_d, dtype=float),
        np.ascontiguousarray(v_d, dtype=float),
        estimate.as_vector(),
        packed,
        geometry,
        limits,
        float(period_s),
        est_out,
        out,
    )
    if _kernel_ready:
        cycle_kernel(*args)
    else:
        with compile_notice("the control cycle"):
            cycle_kernel(*args)
        _kernel_ready = True
    dq = out[_DQ]
    return IKCycle(
        joint_increments_rad=dq,
        joint_velocity_rad_s=dq / period_s,
        dls_joint_velocity_rad_s=out[_QDOT],
        command_limited=out[_LIMITED] > 0.5,
        damping=out[_LAMBDA],
        wrist_weight=out[_W],
        feedback_shaping=out[_RHO],
        pose_error=out[_E],
        estimate=SingularValueEstimate(est_out[0], est_out[1], est_out[2:8], est_out[8:14]),
        crossed=out[_CROSSED] > 0.5,
        damping_fallback=out[_FALLBACK] > 0.5,
        fault=np.int64(out[_FAULT]),
    )
