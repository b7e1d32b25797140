"""The control cycle of :func:`irb_drake.ik_cycle.ik_cycle`, compiled: what a real-time controller runs.

The paper ran its controller as C code on a 25 MHz Motorola 68040 (Section
IV): direct kinematics and Jacobian, ``J^T v`` and ``J^T J + lambda^2 I``,
a Cholesky factorisation (Golub and Van Loan, algorithm 4.2.2) and triangular
solves (algorithms 3.1.1 and 3.1.2), reused by both singular-value estimates.
This module is that program, written with scalar loops and compiled by Numba,
so that its cost per cycle can be measured; the numpy functions of the package
remain the reference, and tests hold this kernel equal to them to 1e-12.

Import it only where speed matters: the first call compiles the kernel (a few
seconds, then cached on disk).  :func:`compiled_ik_cycle` is a drop-in
replacement of ``ik_cycle`` for one run (not a batch).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .estimator import SingularValueEstimate
from .ik_cycle import FALLBACK_DAMPING, IKCycle
from .parameters import CycleSettings
from .robot import CONTROL_PERIOD_S, IRB2000, RobotTable
from .saturation import SATURATION_TOLERANCE

# Layout of the kernel's outputs.
_DQ, _QDOT, _E = slice(0, 6), slice(6, 12), slice(12, 18)
_LAMBDA, _W, _RHO, _CROSSED, _FALLBACK = 18, 19, 20, 21, 22
_LIMITED = slice(23, 29)
OUTPUT_SIZE = 29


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
def cycle_kernel(q, p_d, R_d, v_d, est, settings, geometry, limits, period_s, est_out, out):
    """One control cycle.

    ``est`` / ``est_out``: [sigma5, sigma6, v5 (6), v6 (6)]; ``settings``:
    [epsilon, lambda_max, w_min, feedback_gain, track_sigma5, gain_shaping, constant_damping];
    ``geometry``: [a2, a3, d4, d6]; ``limits``: (3, 6) rows q_min, q_max,
    qdot_max; ``out``: see the module's output layout.
    """
    eps, lam_max, w_min, gain = settings[0], settings[1], settings[2], settings[3]
    track5, shaping, constant = settings[4] > 0.5, settings[5] > 0.5, settings[6] > 0.5
    p = np.empty(3)
    R = np.empty((3, 3))
    J = np.empty((6, 6))
    _kinematics(q, geometry[0], geometry[1], geometry[2], geometry[3], p, R, J)

    sigma_hat = est[1]
    ratio2 = (sigma_hat / eps) ** 2
    inside = sigma_hat < eps
    w = w_min + (1.0 - w_min) * ratio2 if inside else 1.0
    lambda2 = (1.0 - ratio2) * lam_max * lam_max if inside else 0.0
    if constant:
        lambda2 = lam_max * lam_max
    if not shaping:
        rho = 1.0
    elif sigma_hat <= eps:
        rho = 0.0
    elif sigma_hat >= 4.0 * eps:
        rho = 1.0
    else:
        rho = ((sigma_hat - eps) / (3.0 * eps)) ** 2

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

    # (Jt^T Jt + lambda^2 I) qdot = Jt^T vt by Cholesky
    M = np.empty((6, 6))
    y = np.empty(6)
    G = np.empty((6, 6))
    fallback = False
    for _attempt in range(2):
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
        if _cholesky_upper(M, G):
            break
        fallback = True
        lambda2 = max(lam_max, FALLBACK_DAMPING) ** 2
    qdot = out[_QDOT]
    _cholesky_solve(G, y, qdot)

    # one inverse-iteration step of both estimates, sharing G
    x = np.empty(6)
    z = np.empty(6)
    v5_old = est[2:8]
    v6_old = est[8:14]
    _cholesky_solve(G, v6_old, x)
    _cholesky_solve(G, v5_old, z)
    v6 = np.empty(6)
    sigma6 = _rayleigh(x, lambda2, v6)
    crossed = False
    if track5:
        dot = 0.0
        for i in range(6):
            dot += v6[i] * z[i]
        for i in range(6):
            z[i] -= dot * v6[i]
        v5 = np.empty(6)
        sigma5 = _rayleigh(z, lambda2, v5)
        crossed = sigma5 < sigma6
    else:
        v5 = v5_old.copy()
        sigma5 = est[0]
    if crossed:
        est_out[0], est_out[1] = sigma6, sigma5
        est_out[2:8], est_out[8:14] = v6, v5
    else:
        est_out[0], est_out[1] = sigma5, sigma6
        est_out[2:8], est_out[8:14] = v5, v6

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
        clamped = target < lower or target > upper
        if clamped:
            step = min(max(target, lower), upper) - q[i]
        dq[i] = step
        out[_LIMITED.start + i] = 1.0 if (speed_sat or clamped) else 0.0
    out[_LAMBDA] = math.sqrt(lambda2)
    out[_W] = w
    out[_RHO] = rho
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
    est_out = np.empty(14)
    out = np.empty(OUTPUT_SIZE)
    cycle_kernel(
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
    )
