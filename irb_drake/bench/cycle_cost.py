"""What one control cycle costs: ours as its LeafSystem calls it, the closed-loop step alone, any arm's cycle, and
Drake's ``DoDifferentialInverseKinematics`` (a QP), interleaved on the configurations of a Trajectory 1 run."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.model.robot import CONTROL_PERIOD_S


def _stats(times_s) -> dict:
    us = np.asarray(times_s) * 1e6
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)), "calls": int(us.size)}


def irb2000_plant():
    """A finalized MultibodyPlant of the IRb 2000 from the URDF text its table generates (what
    ``models/irb2000.urdf`` holds, so an installed package needs no checkout), its base and tool frames."""
    from pydrake.multibody.plant import MultibodyPlant

    from irb_drake.model.urdf import add_irb2000

    plant = MultibodyPlant(0.0)
    add_irb2000(plant)
    plant.Finalize()
    return plant, plant.GetFrameByName("base_link"), plant.GetFrameByName("tool0")


def bench_cycle(repeats: int = 20) -> dict:
    """Per-cycle cost of the cycle and of Drake's QP on the configurations of a Trajectory 1 (WDLS) run."""
    methods, count, plant_source = _cycle_calls()
    times = _interleaved_times(methods, count, repeats)
    stats = {name: {**_stats(t), "configurations": count} for name, t in times.items()}
    return {
        "ours": stats["cycle"],
        "closed_loop_step": stats["closed_loop_step"],
        "generic_cycle": stats["generic_cycle"],
        "plant_kinematics": {**stats["plant_kinematics"], "source": plant_source},
        "drake_differential_ik": stats["drake_differential_ik"],
    }


def _cycle_calls() -> tuple[dict[str, Callable[[int], object]], int, str]:
    """The calls to time, by name, each at any sample ``k`` of a replayed Trajectory 1 (WDLS) run; the samples; and
    where the plant's kinematics come from."""
    from irb_drake.control import layout
    from irb_drake.io.servo_spec import IDEAL_SERVO
    from irb_drake.loop.closed_loop import closed_loop_step
    from irb_drake.loop.ik_step import DampedLeastSquares
    from irb_drake.model.arm import compiled_arm
    from irb_drake.model.kinematics import IRB2000_KINEMATICS as model
    from irb_drake.model.plant_kinematics import PlantKinematics
    from irb_drake.schemes.drake_diffik import DrakeDifferentialIK

    case = BUILTIN_CASES["traj1-wdls"]
    settings = case.ik.cycle_settings()
    q, p_d, R_d, v_d, estimates = _replayed_run(case, model)
    drake = DrakeDifferentialIK()
    plant_model = PlantKinematics.from_plant(*irb2000_plant())
    n = model.num_joints
    est_out, out = np.empty(layout.estimate_size(n)), np.empty(layout.result_size(n))
    telemetry = np.empty(layout.result_size(n) + layout.estimate_size(n))
    cycle = DampedLeastSquares(settings, model, CONTROL_PERIOD_S).step
    plant_cycle = DampedLeastSquares(settings, plant_model, CONTROL_PERIOD_S).step  # any arm's, as its LeafSystem
    inputs = [[np.array(x) for x in (q[k], p_d[k], R_d, v_d[k], estimates[k])] for k in range(len(q))]
    applied, saturated, clamped = np.empty(n), np.empty(n, np.uint8), np.empty(n, np.uint8)
    work, servo_state = np.empty(layout.work_shape(n)), np.empty(IDEAL_SERVO.state_size(n))
    arm = compiled_arm(model)

    def step(k):
        closed_loop_step(
            q[k],
            p_d[k],
            R_d,
            v_d[k],
            estimates[k],
            settings,
            arm,
            CONTROL_PERIOD_S,
            est_out,
            out,
            applied,
            saturated,
            clamped,
            IDEAL_SERVO.settings(),
            servo_state,
            work,
        )

    methods = {
        # as the LeafSystem calls it: into its telemetry vector, from fresh writable arrays (as Drake's Eval gives)
        "cycle": lambda k: cycle(*inputs[k], telemetry),
        "closed_loop_step": step,
        "generic_cycle": lambda k: plant_cycle(*inputs[k], telemetry),
        "plant_kinematics": lambda k: plant_model.pose_and_jacobian(q[k]),
        "drake_differential_ik": lambda k: drake(q[k], v_d[k]),
    }
    return methods, len(q), plant_model.kinematics_source


def _replayed_run(case, model) -> tuple:
    """A Diagram run of ``case``: its joint angles, the desired motion it followed and the estimate the law held
    at each sample (replayed with the law): ``(q, p_d, R_d, v_d, estimates)``."""
    from irb_drake.control import layout
    from irb_drake.control.cycle import start_estimate
    from irb_drake.loop.ik_step import DampedLeastSquares, telemetry_size
    from irb_drake.model.kinematics import kinematics
    from irb_drake.motion.blended_line import desired_motion
    from irb_drake.sim.simulation import run_case

    logs = run_case(case).logs
    settings = case.ik.cycle_settings()
    q0 = np.array(case.q0)
    pose0 = kinematics(q0)
    p_d, v_d = desired_motion(logs["t"], pose0.p_m, case.dp, case.duration, case.blend)  # the run's inputs
    scheme = DampedLeastSquares(settings, model, CONTROL_PERIOD_S)
    replay = np.empty(telemetry_size(scheme))
    estimates, est = [], start_estimate(q0, settings, model)
    for k in range(len(logs["t"])):
        estimates.append(est)
        scheme.step(logs["q"][k], p_d[k], pose0.R, v_d[k], est, replay)
        est = replay[layout.result_size(model.num_joints) :].copy()
    return logs["q"], p_d, pose0.R, v_d, estimates


def _interleaved_times(methods: dict[str, Callable[[int], object]], count: int, repeats: int) -> dict[str, list[float]]:
    """Each call's times [s] at every sample, ``repeats`` times, the calls taking turns in a new order each time."""
    times: dict[str, list[float]] = {name: [] for name in methods}
    for call in methods.values():  # one call each before the clock (first-call costs: imports, allocations)
        call(0)
    order = list(methods.items())
    shuffle = np.random.default_rng(0)
    for _ in range(repeats):
        for k in range(count):
            # the implementations take turns in a new order each time (a fixed sequence of permutations):
            # whichever runs just after Drake's QP finds the caches holding the QP's data, not its own
            for index in shuffle.permutation(len(order)):
                name, call = order[index]
                start = time.perf_counter()
                call(k)
                times[name].append(time.perf_counter() - start)
    return times
