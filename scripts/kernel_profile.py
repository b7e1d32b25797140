"""Where one control period of the batch engine's compiled loop spends its time, part by part.

Each part of ``closed_loop_step`` (the functions the batch engine and the LeafSystems call) is
timed alone in a compiled loop over the configurations of a Trajectory 1 run, single-threaded,
beside the whole step and the cost of one small Numba array allocation.  Prints a table:

    python scripts/kernel_profile.py [--repeats 200]

The parts overlap nothing but do not add up exactly to the step: the step also copies its
inputs and outputs, and the CPU caches see a different mix.  The loops are compiled when the
script starts (not cached), which takes a minute on a slow machine.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit

from irb_drake.control import layout
from irb_drake.control.cycle import dls_cycle, start_estimate
from irb_drake.control.estimator import estimate_step
from irb_drake.control.faults import input_fault, kinematics_point
from irb_drake.control.linalg import cholesky_upper, damped_solution, damped_system
from irb_drake.control.servo import servo_step
from irb_drake.control.weighting import weight_along, weighting_direction
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.loop.closed_loop import closed_loop_step, compiled_arm
from irb_drake.model.kinematics import IRB2000_KINEMATICS as MODEL
from irb_drake.model.kinematics import closed_form_kinematics, kinematics
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.motion.blended_line import desired_motion, desired_motion_at
from irb_drake.sim.simulation import run_case

_OUTPUT_SIZE = layout.output_size(6)  # a global: Numba freezes it into the loops


@njit
def _kinematics(repeats, q, geometry, lower, upper):
    p, R, J, p_wc = np.empty(3), np.empty((3, 3)), np.empty((6, 6)), np.empty(3)
    for _ in range(repeats):
        for k in range(q.shape[0]):
            closed_form_kinematics(kinematics_point(q[k], lower, upper), geometry, p, R, J, p_wc)


@njit
def _fault_gate(repeats, q, p_d, R_d, v_d, lower, upper):
    codes = 0
    for _ in range(repeats):
        for k in range(q.shape[0]):
            codes += input_fault(q[k], p_d[k], R_d, v_d[k], lower, upper)
    return codes


@njit
def _weighting(repeats, J, est, settings):
    d = np.empty(6)
    for _ in range(repeats):
        for k in range(J.shape[0]):
            weighting_direction(J[k], est[k], settings, d)
            Jt = J[k].copy()
            weight_along(d, 0.5, Jt)


@njit
def _dls_solve(repeats, J, v_d):
    M, G, y, qdot = np.empty((6, 6)), np.empty((6, 6)), np.empty(6), np.empty(6)
    for _ in range(repeats):
        for k in range(J.shape[0]):
            damped_system(J[k], v_d[k], 1e-3, M, y)
            cholesky_upper(M, G)
            damped_solution(G, y, J[k], qdot)


@njit
def _estimates(repeats, J, v_d, est):
    M, G, y, fresh = np.empty((6, 6)), np.empty((6, 6)), np.empty(6), np.empty(est.shape[1])
    for _ in range(repeats):
        for k in range(J.shape[0]):
            damped_system(J[k], v_d[k], 1e-3, M, y)
            cholesky_upper(M, G)
            estimate_step(G, est[k], 1e-3, True, fresh)


@njit
def _law(repeats, q, p, R, J, p_d, R_d, v_d, est, settings, lower, upper, speed, period_s):
    est_out, out = np.empty(est.shape[1]), np.empty(_OUTPUT_SIZE)
    for _ in range(repeats):
        for k in range(q.shape[0]):
            dls_cycle(q[k], p[k], R[k], J[k], p_d[k], R_d, v_d[k], est[k], settings, lower, upper, speed,
                      period_s, est_out, out)  # fmt: skip


@njit
def _servo(repeats, q, dq, servo_settings, lower, upper, speed, period_s):
    state, applied = np.empty(0), np.empty(6)
    saturated, clamped = np.empty(6, np.bool_), np.empty(6, np.bool_)
    for _ in range(repeats):
        for k in range(q.shape[0]):
            servo_step(q[k], dq[k], servo_settings, state, period_s, lower, upper, speed, applied, saturated, clamped)


@njit
def _desired(repeats, samples, p0, dp, duration, blend, period_s):
    p_d, v_d = np.empty(3), np.empty(6)
    for _ in range(repeats):
        for k in range(samples):
            desired_motion_at(k * period_s, p0, dp, duration, blend, p_d, v_d)


@njit
def _step(repeats, q, p_d, R_d, v_d, est, settings, geometry, kinds, fixed, axes, tip, lower, upper, speed, period_s,
          servo_settings):  # fmt: skip
    est_out, out = np.empty(est.shape[1]), np.empty(_OUTPUT_SIZE)
    applied, saturated, clamped, state = np.empty(6), np.empty(6, np.bool_), np.empty(6, np.bool_), np.empty(0)
    for _ in range(repeats):
        for k in range(q.shape[0]):
            closed_loop_step(q[k], p_d[k], R_d, v_d[k], est[k], settings, geometry, kinds, fixed, axes, tip, lower,
                             upper, speed, period_s, est_out, out, applied, saturated, clamped, servo_settings,
                             state)  # fmt: skip


@njit
def _allocations(repeats, samples):
    total = 0.0
    for _ in range(repeats):
        for k in range(samples):
            a = np.empty(6)
            a[0] = k
            total += a[0]
    return total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200, help="passes over the run's configurations")
    repeats = parser.parse_args().repeats

    case = BUILTIN_CASES["traj1-wdls"]
    logs = run_case(case).logs
    q = np.ascontiguousarray(logs["q"])
    samples = len(q)
    settings = case.ik.cycle_settings()
    lower, upper, speed = MODEL.lower_limits_rad, MODEL.upper_limits_rad, MODEL.speed_limits_rad_s
    start = kinematics(np.array(case.q0))
    p_d, v_d = desired_motion(logs["t"], start.p_m, case.dp, case.duration, case.blend)
    p_d, v_d, R_d = np.ascontiguousarray(p_d), np.ascontiguousarray(v_d), np.ascontiguousarray(start.R)
    k = kinematics(q)
    p, R, J = np.ascontiguousarray(k.p_m), np.ascontiguousarray(k.R), np.ascontiguousarray(k.J)
    est = np.array([start_estimate(q[i], settings, MODEL) for i in range(samples)])
    dq = np.ascontiguousarray(logs["qdot_command"] * CONTROL_PERIOD_S)
    servo_settings = case.servo.settings()
    period = CONTROL_PERIOD_S
    parts = {
        "kinematics and Jacobian (with the fault gate's stand-in check)": (
            _kinematics,
            (q, MODEL.geometry, lower, upper),
        ),
        "input fault gate": (_fault_gate, (q, p_d, R_d, v_d, lower, upper)),
        "weighting direction and W J": (_weighting, (J, est, settings)),
        "DLS solve (normal equations, Cholesky, two triangular solves)": (_dls_solve, (J, v_d)),
        "the two estimates (factor and one inverse-iteration step)": (_estimates, (J, v_d, est)),
        "the whole law (dls_cycle)": (_law, (q, p, R, J, p_d, R_d, v_d, est, settings, lower, upper, speed, period)),
        "servo (ideal: the limits)": (_servo, (q, dq, servo_settings, lower, upper, speed, period)),
        "desired motion": (_desired, (samples, start.p_m, np.array(case.dp), case.duration, case.blend, period)),
        "the closed-loop step (closed_loop_step: kinematics, law, servo)": (
            _step,
            (q, p_d, R_d, v_d, est, settings, *compiled_arm(MODEL).arrays(), lower, upper, speed, period,
             servo_settings),
        ),
        "one np.empty(6), for scale": (_allocations, (samples,)),
    }
    print(f"compiling {len(parts)} timing loops (not cached) ...", flush=True)
    for function, args in parts.values():
        function(1, *args)
    print(f"| part | us per period (single thread, {repeats} x {samples} periods) |\n|---|---|")
    for label, (function, args) in parts.items():
        start_s = time.perf_counter()
        function(repeats, *args)
        print(f"| {label} | {(time.perf_counter() - start_s) / (repeats * samples) * 1e6:.3f} |")


if __name__ == "__main__":
    main()
