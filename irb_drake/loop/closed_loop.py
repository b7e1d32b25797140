"""Batch engine: many case studies at once, compiled, with the Diagram's timing and its bits.

:func:`closed_loop_step` is one control period of the closed loop (the
kinematics at the measured ``q``, the cycle of :mod:`irb_drake.control.cycle`,
the servo's saturation); :func:`simulate_batch` runs it for every case in a
parallel loop over runs (blocks of runs on threads, without the GIL).  The Diagram's systems call the same compiled
functions (:class:`~irb_drake.systems.CartesianTrajectorySource`,
:class:`~irb_drake.systems.DampedLeastSquaresIK`,
:class:`~irb_drake.systems.JointIncrementServo`) at the same sample times
``t_k = k T``, so a run's logs are bitwise the Diagram's, and bitwise
independent of the other runs in the batch and of the number of threads.
Sample k holds ``q[k]`` and the command computed from it, and
``q[k+1] = q[k] + sat(dq[k])`` (see :mod:`irb_drake.sim.builders`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import cython
import numpy as np
from cython.cimports.irb_drake.control import layout as L
from cython.cimports.irb_drake.control.cycle import dls_cycle, initial_estimate
from cython.cimports.irb_drake.control.faults import kinematics_point
from cython.cimports.irb_drake.control.linalg import copy_into
from cython.cimports.irb_drake.control.servo import initial_servo_state, servo_step
from cython.cimports.irb_drake.model.kinematics import closed_form_kinematics
from cython.cimports.irb_drake.model.serial_chain import chain_pose_and_jacobian
from cython.cimports.irb_drake.motion.blended_line import desired_motion_at

from irb_drake.analysis.singular_values import monitor_values_batch
from irb_drake.analysis.summary import RunSummary, summarize
from irb_drake.compiled import run_in_blocks
from irb_drake.control import layout
from irb_drake.control.cycle import ik_cycle
from irb_drake.io.cases import Case, step_count
from irb_drake.io.log_signals import LOGGED_SIGNALS
from irb_drake.io.parameters import IKParameters
from irb_drake.loop.telemetry import cycle_columns, named_signals
from irb_drake.model.kinematics import IRB2000_KINEMATICS, ClosedFormKinematics
from irb_drake.model.robot import CONTROL_PERIOD_S


@dataclass(frozen=True)
class CompiledArm:
    """An arm's kinematics as the compiled loop takes them: the IRb 2000's closed form (``geometry``, an empty
    chain) or a serial chain (:class:`~irb_drake.model.serial_chain.SerialChain`'s arrays, ``geometry`` unused)."""

    geometry: np.ndarray
    kinds: np.ndarray
    fixed: np.ndarray
    axes: np.ndarray
    tip: np.ndarray

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``geometry, kinds, fixed, axes, tip``, in the order the compiled functions take them."""
        return (self.geometry, self.kinds, self.fixed, self.axes, self.tip)


def compiled_arm(model) -> CompiledArm | None:
    """The compiled kinematics of ``model``: a :class:`~irb_drake.model.kinematics.ClosedFormKinematics`, or a
    model with a compiled serial chain (``model.serial_chain``, as
    :class:`~irb_drake.model.plant_kinematics.PlantKinematics` has); None for any other model."""
    if isinstance(model, ClosedFormKinematics):
        return CompiledArm(model.geometry, np.zeros(0, np.int64), np.zeros((0, 4, 4)), np.zeros((0, 3)), np.eye(4))
    chain = getattr(model, "serial_chain", None)
    if chain is None:
        return None
    return CompiledArm(np.zeros(4), chain.kinds, chain.fixed, chain.axes, chain.tip)


def arm_kinematics(q, geometry, kinds, fixed, axes, tip, p, R, J, work):
    """Pose ``p``, ``R`` and Jacobian ``J`` (6, n) at ``q`` of the arm a :class:`CompiledArm`'s arrays describe;
    ``work`` is the cycle's work space (``layout.work_shape(n)``)."""
    n = q.shape[0]
    if kinds.shape[0] == 0:
        closed_form_kinematics(q, geometry, p, R, J, work[L.WORK_VECTORS, L.ROW_WRIST_CENTRE, :3])
    else:
        chain_pose_and_jacobian(
            q, kinds, fixed, axes, tip, p, R, J, work[L.WORK_AXES, :n, :3], work[L.WORK_ORIGINS, :n, :3]
        )


def compiled_cycle(
    q, p_d, R_d, v_d, est, settings, geometry, kinds, fixed, axes, tip, lower, upper, speed, period_s, est_out, out,
    work,
):  # fmt: skip
    """The controller's cycle at the measured ``q`` (n,) of a compiled arm (:class:`CompiledArm`'s arrays):
    kinematics, then the law.

    Writes the cycle's outputs (:mod:`irb_drake.control.layout`) into ``out`` and the next estimate into
    ``est_out``.  Faulted joint angles are evaluated at the fault gate's stand-in (the cycle holds still).
    ``work`` is the cycle's work space (``layout.work_shape(n)``).
    """
    n = q.shape[0]
    point: cython.double[:] = work[L.WORK_VECTORS, L.ROW_KINEMATICS_POINT, :n]
    p: cython.double[:] = work[L.WORK_VECTORS, L.ROW_POSITION, :3]
    R: cython.double[:, :] = work[L.WORK_ORIENTATION, :3, :3]
    J: cython.double[:, :] = work[L.WORK_JACOBIAN, :6, :n]
    kinematics_point(q, lower, upper, point)
    arm_kinematics(point, geometry, kinds, fixed, axes, tip, p, R, J, work)
    dls_cycle(q, p, R, J, p_d, R_d, v_d, est, settings, lower, upper, speed, period_s, est_out, out, work)


def closed_loop_step(
    q, p_d, R_d, v_d, est, settings, geometry, kinds, fixed, axes, tip, lower, upper, speed, period_s, est_out, out,
    applied, saturated, clamped, servo_settings, servo_state, work,
):  # fmt: skip
    """One period of the closed loop at the measured ``q`` (n,): the controller's cycle, then the servo.

    Writes :func:`compiled_cycle`'s results and the increment the servo applies, with its limit
    flags (``uint8`` views of boolean arrays), into ``applied``, ``saturated``, ``clamped``, and advances
    the servo's ``servo_state`` (:func:`irb_drake.control.servo.servo_step`); the next measured angles are
    ``q + applied``.
    """
    compiled_cycle(
        q, p_d, R_d, v_d, est, settings, geometry, kinds, fixed, axes, tip, lower, upper, speed, period_s, est_out, out,
        work,
    )  # fmt: skip
    n = q.shape[0]
    servo_step(q, out[0:n], servo_settings, servo_state, period_s, lower, upper, speed, applied, saturated, clamped)


#: ``cycle(q, p_d, R_d, v_d, estimate, values)``: see :func:`telemetry_cycle`.
TelemetryCycle = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], None]


@cython.cclass
class BoundCycle:
    """:func:`compiled_cycle` with its constant arguments bound once: the settings, the arm, its limits, the
    period and a work space; :meth:`step` takes what changes from cycle to cycle.

    :meth:`step` holds the GIL, so one work space serves every context of the system, from any thread.
    """

    def __init__(self, settings, arm: CompiledArm, lower, upper, speed, period_s):
        n = lower.shape[0]
        self.settings = np.array(settings, dtype=float)
        self.geometry, self.kinds, self.fixed, self.axes, self.tip = (a.copy() for a in arm.arrays())
        self.lower, self.upper, self.speed = (np.array(x, dtype=float) for x in (lower, upper, speed))
        self.period_s = period_s
        self.work = np.empty(layout.work_shape(n))
        self.size = layout.output_size(n)

    def step(self, q, p_d, R_d, v_d, est, values):
        """One cycle at ``q`` (n,): the outputs, then the updated estimate, into ``values``."""
        compiled_cycle(
            q, p_d, R_d, v_d, est, self.settings, self.geometry, self.kinds, self.fixed, self.axes, self.tip,
            self.lower, self.upper, self.speed, self.period_s, values[self.size :], values[: self.size], self.work,
        )  # fmt: skip


def telemetry_cycle(settings: np.ndarray, model, period_s: float) -> TelemetryCycle:
    """The cycle as a controller's ``telemetry`` port computes it, its constant arguments bound once.

    ``cycle(q_rad, p_d_m, R_d, v_d, estimate, values)`` runs one cycle of
    :func:`irb_drake.control.cycle.dls_cycle` for ``model`` (a
    :class:`~irb_drake.model.kinematics.KinematicModel`) with ``settings``
    (:meth:`irb_drake.io.parameters.IKParameters.cycle_settings`) and writes the cycle's
    outputs, then the updated estimate, into ``values``
    (:func:`irb_drake.loop.telemetry.controller_size` long).  ``R_d`` is (3, 3).

    For a compiled arm (:func:`compiled_arm`: the closed-form IRb 2000, or a serial chain) this is
    one compiled call, kinematics and law together (:class:`BoundCycle`); its arrays are float64
    arrays of any strides, the inputs may be read-only.  Any other model's pose and Jacobian come
    from the model, in Python, and the law is the same compiled call.
    """
    n = model.num_joints
    size = layout.output_size(n)
    period_s = float(period_s)
    arm = compiled_arm(model)
    if arm is None:
        work = np.empty(layout.work_shape(n))

        def generic(q, p_d, R_d, v_d, estimate, values):
            ik_cycle(
                q, p_d, R_d, v_d, estimate, settings, model, period_s,
                out=values[:size], estimate_out=values[size:], work=work,
            )  # fmt: skip

        return generic
    limits = (model.lower_limits_rad, model.upper_limits_rad, model.speed_limits_rad_s)
    return BoundCycle(settings, arm, *limits, period_s).step


# the rows of a run's state (see _simulate_run), one row each
_Q = cython.declare(cython.Py_ssize_t, 0)
_P0 = cython.declare(cython.Py_ssize_t, 1)
_OUT = cython.declare(cython.Py_ssize_t, 2)
_P_D = cython.declare(cython.Py_ssize_t, 3)
_V_D = cython.declare(cython.Py_ssize_t, 4)
_SERVO = cython.declare(cython.Py_ssize_t, 5)
RUN_STATE_ROWS = 6


def _simulate_runs(
    q0, dp, duration, blend, settings, servo_settings, servo_size, steps, period_s, geometry, kinds, fixed, axes, tip,
    lower, upper, speed, q_log, p_d_log, out_columns, out_log, est_log, applied_log, saturated_log, clamped_log,
    state, estimates, R0, work,
):  # fmt: skip
    """Every run of a block of the batch, without the GIL: :func:`_simulate_run` for each, in one work space."""
    r: cython.Py_ssize_t
    with cython.nogil:
        for r in range(q0.shape[0]):
            _simulate_run(
                r, q0, dp, duration, blend, settings, servo_settings, servo_size, steps, period_s, geometry, kinds,
                fixed, axes, tip, lower, upper, speed, q_log, p_d_log, out_columns, out_log, est_log, applied_log,
                saturated_log, clamped_log, state, estimates, R0, work,
            )  # fmt: skip


def _simulate_run(
    r, q0, dp, duration, blend, settings, servo_settings, servo_size, steps, period_s, geometry, kinds, fixed, axes,
    tip, lower, upper, speed, q_log, p_d_log, out_columns, out_log, est_log, applied_log, saturated_log, clamped_log,
    state, estimates, R0, work,
):  # fmt: skip
    """Run ``r`` of the batch: the Diagram's sample times, its cycle and its servo.  ``state`` holds the run's
    vectors (the rows ``_Q`` ... ``_SERVO``, each a prefix of its row), ``estimates`` (2, ``layout.estimate_size(n)``)
    the estimate and the next one, ``R0`` its desired orientation, ``work`` the cycle's work space."""
    i: cython.Py_ssize_t
    k: cython.Py_ssize_t
    c: cython.Py_ssize_t
    n = q0.shape[1]
    q: cython.double[:] = state[_Q, :n]
    p0: cython.double[:] = state[_P0, :3]
    est: cython.double[:] = estimates[0]
    est_out: cython.double[:] = estimates[1]
    out: cython.double[:] = state[_OUT]  # the cycle writes its outputs at the start of the row
    p_d: cython.double[:] = state[_P_D, :3]
    v_d: cython.double[:] = state[_V_D, :6]
    servo_state: cython.double[:] = state[_SERVO, : servo_size[r]]
    J: cython.double[:, :] = work[L.WORK_JACOBIAN, :6, :n]
    copy_into(q, q0[r])
    arm_kinematics(q, geometry, kinds, fixed, axes, tip, p0, R0, J, work)
    initial_estimate(J, settings[r], est, work)
    initial_servo_state(q, servo_settings[r], servo_state)
    for k in range(steps + 1):
        desired_motion_at(k * period_s, p0, dp[r], duration[r], blend[r], p_d, v_d)
        copy_into(q_log[r, _slot(q_log.shape[1], k)], q)
        copy_into(p_d_log[r, _slot(p_d_log.shape[1], k)], p_d)
        a = _slot(applied_log.shape[1], k)
        closed_loop_step(
            q, p_d, R0, v_d, est, settings[r], geometry, kinds, fixed, axes, tip, lower, upper, speed, period_s,
            est_out, out, applied_log[r, a], saturated_log[r, _slot(saturated_log.shape[1], k)],
            clamped_log[r, _slot(clamped_log.shape[1], k)], servo_settings[r], servo_state, work,
        )  # fmt: skip
        kept = _slot(out_log.shape[1], k)
        for c in range(out_columns.shape[0]):  # only the columns the recorded signals read
            out_log[r, kept, c] = out[out_columns[c]]
        copy_into(est_log[r, _slot(est_log.shape[1], k)], est_out[0:2])
        for i in range(n):
            q[i] = q[i] + applied_log[r, a, i]
        copy_into(est, est_out)


def _slot(kept, k):
    """Where sample ``k`` goes in a log that keeps ``kept`` samples per run: its own row, or row 0 of a log
    not kept (one sample deep, overwritten)."""
    return k if kept > 1 else 0


def _jacobians(q, geometry, kinds, fixed, axes, tip, J, work):
    k: cython.Py_ssize_t
    p: cython.double[:] = work[L.WORK_VECTORS, L.ROW_POSITION, :3]
    R: cython.double[:, :] = work[L.WORK_ORIENTATION, :3, :3]
    for k in range(q.shape[0]):
        arm_kinematics(q[k], geometry, kinds, fixed, axes, tip, p, R, J[k], work)


def arm_jacobians(arm: CompiledArm, q: np.ndarray) -> np.ndarray:
    """The Jacobians (..., 6, n) of the arm at joint angles ``q`` (..., n)."""
    q = np.asarray(q, dtype=float)
    flat = np.ascontiguousarray(q.reshape(-1, q.shape[-1]))
    J = np.empty((flat.shape[0], 6, flat.shape[1]))
    geometry, kinds, fixed, axes, tip = arm.arrays()
    _jacobians(flat, geometry, kinds, fixed, axes, tip, J, np.empty(layout.work_shape(flat.shape[1])))
    return J.reshape(*q.shape[:-1], 6, q.shape[-1])


#: The kernel's logs each signal needs (the others are kept one sample deep and overwritten).
_NEEDS = {
    "q": ("q",),
    "qdot": ("applied",),
    "speed_saturated": ("saturated",),
    "range_clamped": ("clamped",),
    "sigma_estimates": ("est",),
    "p_desired": ("p_d",),
    "singular_values": ("q", "out"),
    "jacobian_singular_values": ("q",),
}


@dataclass
class BatchResult:
    cases: list[Case]
    logs: dict[str, np.ndarray]  # name -> (runs, samples, ...)

    def run_logs(self, i: int) -> dict[str, np.ndarray]:
        """The logs of run ``i``, as :func:`irb_drake.sim.simulation.simulate` returns them."""
        return {name: data[i] if name != "t" else data for name, data in self.logs.items()}

    def summaries(self, period_s: float = CONTROL_PERIOD_S) -> list[RunSummary]:
        """:func:`irb_drake.analysis.summary.summarize` of every run (needs every signal recorded)."""
        return [summarize(case, self.run_logs(i), period_s=period_s) for i, case in enumerate(self.cases)]


def simulate_batch(
    cases: Iterable[Case],
    *,
    record: Iterable[str] | None = None,
    period_s: float = CONTROL_PERIOD_S,
    model=IRB2000_KINEMATICS,
    parameters: IKParameters | None = None,
) -> BatchResult:
    """Simulate cases that last the same number of control periods, all at once, on the arm of ``model``.

    ``model`` is a compiled arm (:func:`compiled_arm`): the IRb 2000's closed form, or the
    :class:`~irb_drake.model.plant_kinematics.PlantKinematics` of the cases' ``[robot]`` table
    (:func:`irb_drake.sim.simulation.case_model`) with a serial chain.  ``record`` names the signals
    to keep (default: all of :data:`irb_drake.io.log_signals.LOGGED_SIGNALS`); leaving out the
    monitor's singular values saves a full SVD per run and sample.  ``parameters``, when given,
    replace every case's own controller parameters.
    """
    cases = list(cases)
    arm = compiled_arm(model)
    if arm is None:
        reason = getattr(model, "kinematics_source", "it is neither the closed form nor a serial chain")
        raise ValueError(f"the batch engine runs compiled arms only; {model.name}: {reason}")
    if any(c.robot is not None for c in cases) and isinstance(model, ClosedFormKinematics):
        raise ValueError("[robot] cases need model=, their arm's model (irb_drake.sim.simulation.case_model)")
    counts = {step_count(c.duration, period_s) for c in cases}
    if len(counts) != 1:
        raise ValueError(f"cases in one batch must last the same number of periods, got {sorted(counts)}")
    steps = counts.pop()
    record = tuple(LOGGED_SIGNALS) if record is None else tuple(record)
    unknown = set(record) - set(LOGGED_SIGNALS)
    if unknown:
        raise ValueError(f"unknown signals {sorted(unknown)}")

    runs, samples, n = len(cases), steps + 1, model.num_joints
    if parameters is None:
        settings = np.array([c.ik.cycle_settings(model.wrist_joints) for c in cases])
    else:
        settings = np.tile(parameters.cycle_settings(model.wrist_joints), (runs, 1))
    kept = {log for name in record for log in _NEEDS.get(name, ("out",))}

    def log(name: str, size: int, dtype=float) -> np.ndarray:
        return np.empty((runs, samples if name in kept else 1, size), dtype=dtype)

    q_log, p_d_log, est_log = log("q", n), log("p_d", 3), log("est", 2)
    # only the columns of the cycle's output vector that the recorded signals read
    out_columns = cycle_columns(record, n)
    out_log = log("out", len(out_columns))
    position = np.full(layout.output_size(n), -1)
    position[out_columns] = np.arange(len(out_columns))

    def cycle(part: slice) -> np.ndarray:
        return out_log[..., position[part]]

    applied, saturated, clamped = log("applied", n), log("saturated", n, np.bool_), log("clamped", n, np.bool_)
    servo_sizes = np.array([c.servo.state_size(n) for c in cases], dtype=np.int64)
    width = max(layout.output_size(n), int(servo_sizes.max(initial=0)))
    geometry, kinds, fixed, axes, tip = arm.arrays()
    per_run = (
        np.array([c.q0 for c in cases]), np.array([c.dp for c in cases]), np.array([c.duration for c in cases]),
        np.array([c.blend for c in cases]), settings, np.array([c.servo.settings() for c in cases]), servo_sizes,
    )  # fmt: skip
    logs_of_runs = (q_log, p_d_log, np.asarray(out_columns, dtype=np.int64), out_log, est_log, applied,
                    saturated.view(np.uint8), clamped.view(np.uint8))  # fmt: skip

    def block(start: int, stop: int) -> None:  # runs start..stop-1, in views and a work space of their own
        q0, dp, duration, blend, run_settings, servo_settings, sizes = (x[start:stop] for x in per_run)
        q_of, p_d_of, columns, out_of, est_of, applied_of, saturated_of, clamped_of = (
            x if x is logs_of_runs[2] else x[start:stop] for x in logs_of_runs
        )  # the columns are the same for every run
        _simulate_runs(
            q0, dp, duration, blend, run_settings, servo_settings, sizes, steps, float(period_s), geometry,
            kinds, fixed, axes, tip, model.lower_limits_rad, model.upper_limits_rad, model.speed_limits_rad_s, q_of,
            p_d_of, columns, out_of,
            est_of, applied_of, saturated_of, clamped_of, np.empty((RUN_STATE_ROWS, width)),
            np.empty((2, layout.estimate_size(n))), np.empty((3, 3)),
            np.empty(layout.work_shape(n)),
        )  # fmt: skip

    run_in_blocks(runs, block)
    logs = {"t": np.arange(samples) * period_s}
    logs.update(
        named_signals(
            record,
            n,
            period_s,
            cycle=cycle,
            sigma_estimates=est_log,
            q=q_log,
            applied=applied,
            speed_saturated=saturated,
            range_clamped=clamped,
            p_desired=p_d_log,
            monitor=lambda q, w, d: monitor_values_batch(arm_jacobians(arm, q), w, d),
        )
    )
    return BatchResult(cases, logs)
