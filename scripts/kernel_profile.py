"""Where one control period of the batch engine's compiled loop spends its time, part by part.

Each part of ``closed_loop_step`` (the functions the batch engine and the LeafSystems call) is
timed alone in a compiled loop (:mod:`irb_drake.bench.kernel_parts`, built with the engine) over the
configurations of a Trajectory 1 run, single-threaded, beside the whole step.  Prints a table:

    python scripts/kernel_profile.py [--repeats 2000]

Needs a checkout (it is a script), and the package installed.  The parts overlap nothing but do not
add up exactly to the step: the step also copies its inputs and outputs, and the CPU caches see a
different mix.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from irb_drake.bench import kernel_parts as parts
from irb_drake.control import layout
from irb_drake.control.cycle import start_estimate
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.model.arm import compiled_arm
from irb_drake.model.kinematics import IRB2000_KINEMATICS as MODEL
from irb_drake.model.kinematics import kinematics
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.motion.blended_line import desired_motion
from irb_drake.sim.simulation import run_case


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2000, help="passes over the run's configurations")
    repeats = parser.parse_args().repeats

    case = BUILTIN_CASES["traj1-wdls"]
    logs = run_case(case).logs
    q = np.ascontiguousarray(logs["q"])
    samples, n = q.shape
    settings = case.ik.cycle_settings()
    start = kinematics(np.array(case.q0))
    p_d, v_d = desired_motion(logs["t"], start.p_m, case.dp, case.duration, case.blend)
    k = kinematics(q)
    est = np.array([start_estimate(q[i], settings, MODEL) for i in range(samples)])
    dq = np.ascontiguousarray(logs["qdot_command"] * CONTROL_PERIOD_S)
    servo_settings, servo_state = case.servo.settings(), np.empty(case.servo.state_size(n))
    arm = compiled_arm(MODEL)
    T = CONTROL_PERIOD_S
    work = np.empty(layout.work_shape(n))
    est_out, out = np.empty(layout.estimate_size(n)), np.empty(layout.result_size(n))
    applied, flags = np.empty(n), (np.empty(n, np.uint8), np.empty(n, np.uint8))
    loops = {
        "kinematics and Jacobian (with the fault gate's stand-in check)": lambda r: parts.time_kinematics(
            r, q, arm, work
        ),
        "input fault gate": lambda r: parts.time_fault_gate(r, q, p_d, start.R, v_d, arm.limits),
        "weighting direction and W J": lambda r: parts.time_weighting(r, k.J, est, settings, work),
        "DLS solve (normal equations, Cholesky, two triangular solves)": lambda r: parts.time_factored(
            r, k.J, v_d, est, work, False
        ),
        "the two estimates (normal equations, Cholesky, one inverse-iteration step)": lambda r: parts.time_factored(
            r, k.J, v_d, est, work, True
        ),
        "the whole law (dls_cycle)": lambda r: parts.time_law(
            r, q, k.p_m, k.R, k.J, p_d, start.R, v_d, est, settings, arm.limits, T, est_out, out, work
        ),
        "servo (ideal: the limits)": lambda r: parts.time_servo(
            r, q, dq, servo_settings, servo_state, T, arm.limits, applied, *flags
        ),
        "desired motion": lambda r: parts.time_desired_motion(
            r, samples, start.p_m, np.array(case.dp), case.duration, case.blend, T, np.empty(3), np.empty(6)
        ),
        "the closed-loop step (closed_loop_step: kinematics, law, servo)": lambda r: parts.time_step(
            r,
            q,
            p_d,
            start.R,
            v_d,
            est,
            settings,
            arm,
            T,
            est_out,
            out,
            applied,
            *flags,
            servo_settings,
            servo_state,
            work,
        ),
    }
    print(f"| part | us per period (single thread, {repeats} x {samples} periods) |\n|---|---|")
    for label, loop in loops.items():
        loop(1)
        start_s = time.perf_counter()
        loop(repeats)
        print(f"| {label} | {(time.perf_counter() - start_s) / (repeats * samples) * 1e6:.3f} |")


if __name__ == "__main__":
    main()
