"""Small adapters from the compiled law's in-place functions to values, for the tests to call."""

from __future__ import annotations

from types import SimpleNamespace
from typing import NamedTuple

import numpy as np

from irb_drake.control import layout
from irb_drake.control.cycle import IKCycle
from irb_drake.control.estimator import SingularValueEstimate, estimate_step
from irb_drake.control.estimator import estimate_from_svd as _estimate_from_svd
from irb_drake.control.linalg import cholesky_solve, cholesky_upper, normal_equations
from irb_drake.control.saturation import saturate_increments
from irb_drake.io.servo_spec import IDEAL_SERVO
from irb_drake.loop.closed_loop import closed_loop_step
from irb_drake.loop.ik_step import DampedLeastSquares, cycle_of, telemetry_size
from irb_drake.model.arm import compiled_arm
from irb_drake.model.joint_limits import joint_limits
from irb_drake.model.kinematics import IRB2000_KINEMATICS
from irb_drake.model.robot import CONTROL_PERIOD_S


def damped_normal_matrix(J: np.ndarray, lambda2: float) -> np.ndarray:
    J = np.ascontiguousarray(J, dtype=float)
    M, y = np.empty((J.shape[1], J.shape[1])), np.empty(J.shape[1])
    normal_equations(J, np.zeros(J.shape[0]), float(lambda2), M, y)
    return M


def factor(M: np.ndarray) -> tuple[np.ndarray, bool]:
    G = np.zeros_like(M)
    ok = cholesky_upper(np.ascontiguousarray(M, dtype=float), G)
    return G, ok


def solve(G: np.ndarray, b: np.ndarray) -> np.ndarray:
    x = np.empty(len(b))
    cholesky_solve(G, np.ascontiguousarray(b, dtype=float), x)
    return x


def dls_solve(J: np.ndarray, v: np.ndarray, lambda2: float) -> tuple[np.ndarray, np.ndarray, bool]:
    """The law's DLS solve (eqs. 28-30): ``(qdot, G, ok)``."""
    J = np.ascontiguousarray(J, dtype=float)
    n = J.shape[1]
    M, y = np.empty((n, n)), np.empty(n)
    normal_equations(J, np.ascontiguousarray(v, dtype=float), float(lambda2), M, y)
    G, ok = factor(M)
    return (solve(G, y) if ok else np.full(n, np.nan)), G, ok


def estimate_from_svd(J: np.ndarray) -> np.ndarray:
    m = min(J.shape)
    out, side = np.empty(2 + 2 * m), max(J.shape)
    _estimate_from_svd(np.asarray(J, dtype=float), out, np.empty((3, side, side)))
    return out


def update_estimate(G: np.ndarray, est: np.ndarray, lambda2: float, track_sigma5: bool) -> tuple[np.ndarray, bool]:
    out = np.empty_like(est)
    work = np.empty((4, G.shape[0]))
    crossed = estimate_step(G, np.asarray(est, dtype=float), float(lambda2), bool(track_sigma5), out, work)
    return out, crossed


def one_cycle(q, p_d, R_d, v_d, estimate, settings, model=IRB2000_KINEMATICS, period_s=CONTROL_PERIOD_S) -> IKCycle:
    """One step of the paper's scheme (:class:`~irb_drake.loop.ik_step.DampedLeastSquares`) for ``model``, viewed."""
    scheme = DampedLeastSquares(settings, model, period_s)
    telemetry = np.empty(telemetry_size(scheme))
    scheme.step(q, p_d, R_d, v_d, estimate, telemetry)
    return cycle_of(scheme, telemetry)


def estimate_view(J: np.ndarray) -> SingularValueEstimate:
    """The exact estimate of ``J`` as a named view."""
    return SingularValueEstimate.from_vector(estimate_from_svd(J))


def run_cycle(q, p_d, R_d, v_d, estimate, settings, period_s: float = CONTROL_PERIOD_S) -> SimpleNamespace:
    """The law's cycle for the IRb 2000, its estimate as a named view."""
    est = estimate.as_vector() if isinstance(estimate, SingularValueEstimate) else estimate
    c = one_cycle(q, p_d, R_d, v_d, est, settings, IRB2000_KINEMATICS, period_s)
    return SimpleNamespace(**{**c.as_dict(), "estimate": SingularValueEstimate.from_vector(c.estimate)})


class Saturated(NamedTuple):
    dq_rad: np.ndarray
    speed_saturated: np.ndarray
    range_clamped: np.ndarray


def saturate(q: np.ndarray, dq: np.ndarray, period_s: float = CONTROL_PERIOD_S) -> Saturated:
    """The law's saturation of the IRb 2000 for one configuration or a batch (leading dimensions)."""
    q, dq = np.broadcast_arrays(np.asarray(q, dtype=float), np.asarray(dq, dtype=float))
    flat_q, flat_dq = q.reshape(-1, 6), dq.reshape(-1, 6)
    out = Saturated(np.empty_like(flat_q), np.empty(flat_q.shape, bool), np.empty(flat_q.shape, bool))
    limits = joint_limits(IRB2000_KINEMATICS)
    for k in range(len(flat_q)):
        saturate_increments(
            np.ascontiguousarray(flat_q[k]),
            np.ascontiguousarray(flat_dq[k]),
            float(period_s),
            limits,
            out.dq_rad[k],
            out.speed_saturated[k].view(np.uint8),
            out.range_clamped[k].view(np.uint8),
        )
    return Saturated(*(a.reshape(q.shape) for a in out))


class ClosedLoop:
    """The closed-loop step (:func:`~irb_drake.loop.closed_loop.closed_loop_step`: the cycle, then the ideal servo)
    of ``model`` with its outputs and work space: :meth:`step` fills ``est_out``, ``out`` (the cycle's result) and
    the servo's ``applied``, ``saturated`` and ``clamped``."""

    def __init__(self, settings, model=IRB2000_KINEMATICS, period_s: float = CONTROL_PERIOD_S):
        n = model.num_joints
        self.settings, self.arm, self.period_s = settings, compiled_arm(model), period_s
        self.est_out, self.out = np.empty(layout.estimate_size(n)), np.empty(layout.result_size(n))
        self.applied, self.saturated, self.clamped = np.empty(n), np.empty(n, np.uint8), np.empty(n, np.uint8)
        self.work, self.servo_state = np.empty(layout.work_shape(n)), np.empty(IDEAL_SERVO.state_size(n))

    def step(self, q, p_d, R_d, v_d, est) -> None:
        closed_loop_step(
            q,
            p_d,
            R_d,
            v_d,
            est,
            self.settings,
            self.arm,
            self.period_s,
            self.est_out,
            self.out,
            self.applied,
            self.saturated,
            self.clamped,
            IDEAL_SERVO.settings(),
            self.servo_state,
            self.work,
        )
