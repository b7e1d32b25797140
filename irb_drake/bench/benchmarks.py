"""``irb-drake bench``: what the controller costs per cycle, and how fast the diagram runs.

Measured in one process, on the configurations of a Trajectory 1 run:

* per control cycle (kinematics + Jacobian + weighting + DLS solve + both
  estimates + limiting): the compiled cycle as the LeafSystem calls it
  (:class:`irb_drake.loop.ik_step.DampedLeastSquares`' ``step``, through its Python wrapper), the
  compiled closed-loop step alone (:func:`irb_drake.loop.closed_loop.closed_loop_step`),
  the same cycle for any arm, as its LeafSystem calls it (the IRb 2000's URDF through
  :class:`~irb_drake.model.plant_kinematics.PlantKinematics`, whose compiled serial chain,
  read once from the MultibodyPlant, and the law are one compiled call), that arm's pose and
  Jacobian call alone,
  and Drake's ``DoDifferentialInverseKinematics`` (a QP); calls interleaved,
  each timed on its own, median and 99th percentile;
* the Trajectory 1 Diagram's real-time factor (simulated / wall time), with and
  without its loggers;
* the batch engine: 10,000 Trajectory-1 runs at once.

The paper's controller is the reference: one cycle per 12 ms period on a 25 MHz
Motorola 68040, whose parts the paper counts (127 flops kinematics and Jacobian,
466 DLS solve, 92 sigma6 estimate, 115 sigma5 estimate; their sum, 800, is ours:
the paper states no total).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from irb_drake.bench.flop_count import PAPER_FLOPS, PARTS, count_cycle_flops
from irb_drake.compiled import engine_threads
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.io.log_signals import LOGGED_SIGNALS
from irb_drake.io.machine import machine_description
from irb_drake.loop.telemetry import AFTER_THE_RUN
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.sim.builders import TELEMETRY_PORTS

PAPER_BUDGET_S = CONTROL_PERIOD_S
#: Double-precision flops one core can finish per clock cycle, scalar code: two fused multiply-add units of
#: 2 flops each (x86-64 since Haswell and Zen).  The physical limit of a cycle's time is its flop count over
#: this times the clock rate.
SCALAR_FLOPS_PER_CYCLE = 4
_PART_LABELS = {
    "kinematics": "kinematics and Jacobian",
    "dls_solve": "DLS solve",
    "sigma6": "sigma6 estimate",
    "sigma5": "sigma5 estimate",
    "other": "the rest of the law",
}
#: The targets each run of the bench is held against (ratios are measured against anchors in the same run).
TARGETS = {
    "cycle_fraction_of_drake": 0.05,  # the cycle as the LeafSystem calls it, against DoDifferentialInverseKinematics
    "realtime_multiple_of_drake_integrator": 3.0,  # the case Diagram with full logging, against Drake's integrator
    "generic_cycle_fraction_of_drake": 0.1,  # the same for any arm, with the user's plant
    "batch_cycles_per_s": 1_000_000.0,
    "batch_serial_chain_cycles_per_s": 500_000.0,  # any arm: a serial chain read from its plant
    # `irb-drake run traj1-wdls` in a new process, over a bare `import pydrake.systems` in a new process: the same
    # for the first run after an install and any later one (nothing compiles at run time)
    "start_over_pydrake_import_s": 0.8,
}


def _stats(times_s) -> dict:
    us = np.asarray(times_s) * 1e6
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)), "calls": int(us.size)}


def _irb2000_plant():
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
    from irb_drake.control import layout
    from irb_drake.control.cycle import start_estimate
    from irb_drake.io.servo_spec import IDEAL_SERVO
    from irb_drake.loop.closed_loop import closed_loop_step
    from irb_drake.loop.ik_step import DampedLeastSquares, telemetry_size
    from irb_drake.model.arm import compiled_arm
    from irb_drake.model.kinematics import IRB2000_KINEMATICS as model
    from irb_drake.model.kinematics import kinematics
    from irb_drake.model.plant_kinematics import PlantKinematics
    from irb_drake.motion.blended_line import desired_motion
    from irb_drake.schemes.drake_diffik import DrakeDifferentialIK
    from irb_drake.sim.simulation import run_case

    case = BUILTIN_CASES["traj1-wdls"]
    logs = run_case(case).logs
    settings = case.ik.cycle_settings()
    q0 = np.array(case.q0)
    pose0 = kinematics(q0)
    R_d = pose0.R
    p_d, v_d = desired_motion(logs["t"], pose0.p_m, case.dp, case.duration, case.blend)  # the run's inputs
    scheme = DampedLeastSquares(settings, model, CONTROL_PERIOD_S)
    replay = np.empty(telemetry_size(scheme))
    estimates, est = [], start_estimate(q0, settings, model)  # the estimate of every sample: replay the run
    for k in range(len(logs["t"])):
        estimates.append(est)
        scheme.step(logs["q"][k], p_d[k], R_d, v_d[k], est, replay)
        est = replay[layout.result_size(model.num_joints) :].copy()
    drake = DrakeDifferentialIK()
    plant_model = PlantKinematics.from_plant(*_irb2000_plant())
    n = model.num_joints
    est_out, out = np.empty(layout.estimate_size(n)), np.empty(layout.result_size(n))
    telemetry = np.empty(layout.result_size(n) + layout.estimate_size(n))
    cycle = scheme.step
    plant_cycle = DampedLeastSquares(
        settings, plant_model, CONTROL_PERIOD_S
    ).step  # any arm's, as its LeafSystem calls it
    inputs = [[np.array(x) for x in (logs["q"][k], p_d[k], R_d, v_d[k], estimates[k])] for k in range(len(logs["t"]))]
    applied, saturated, clamped = np.empty(n), np.empty(n, np.uint8), np.empty(n, np.uint8)
    work, servo_state = np.empty(layout.work_shape(n)), np.empty(IDEAL_SERVO.state_size(n))
    arm = compiled_arm(model)

    def step(k):
        closed_loop_step(
            logs["q"][k],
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
        "plant_kinematics": lambda k: plant_model.pose_and_jacobian(logs["q"][k]),
        "drake_differential_ik": lambda k: drake(logs["q"][k], v_d[k]),
    }
    times = {name: [] for name in methods}
    for call in methods.values():  # one call each before the clock (first-call costs: imports, allocations)
        call(0)
    order = list(methods.items())
    shuffle = np.random.default_rng(0)
    for _ in range(repeats):
        for k in range(len(logs["t"])):
            # the implementations take turns in a new order each time (a fixed sequence of permutations):
            # whichever runs just after Drake's QP finds the caches holding the QP's data, not its own
            for index in shuffle.permutation(len(order)):
                name, call = order[index]
                start = time.perf_counter()
                call(k)
                times[name].append(time.perf_counter() - start)
    stats = {name: {**_stats(t), "configurations": len(logs["t"])} for name, t in times.items()}
    return {
        "ours": stats["cycle"],
        "closed_loop_step": stats["closed_loop_step"],
        "generic_cycle": stats["generic_cycle"],
        "plant_kinematics": {**stats["plant_kinematics"], "source": plant_model.kinematics_source},
        "drake_differential_ik": stats["drake_differential_ik"],
    }


def _realtime(walls_s: list[float], steps: int) -> dict:
    wall = float(np.median(walls_s))
    simulated = steps * CONTROL_PERIOD_S
    return {
        "wall_s": wall,
        "realtime_factor": simulated / wall,
        "realtime_factor_range": [simulated / max(walls_s), simulated / min(walls_s)],
        "per_step_us": wall / steps * 1e6,
        "steps": steps,
        "repeats": len(walls_s),
    }


def bench_realtime(repeats: int = 5) -> dict:
    """Real-time factors of the Trajectory 1 Diagram (1.5 s simulated), with and without its loggers, and of
    Drake's integrator (:func:`drake_integrator_run`): medians of ``repeats`` runs after one warm-up each.

    Each wall time is the Simulator's ``AdvanceTo`` alone, as for Drake's integrator. With full logging, the
    time then taken to read the log into the named signals, those computed after the run included
    (:meth:`~irb_drake.sim.builders.CaseDiagram.collect_logs`), is ``logs_s``, and
    ``realtime_factor_with_logs`` counts it in.

    The three take turns, repeat after repeat, so that a change of this machine's speed during the
    measurement reaches all three alike rather than the one measured last.
    """
    from pydrake.systems.analysis import Simulator

    from irb_drake.io.cases import step_count
    from irb_drake.sim.builders import build_case_diagram

    case = BUILTIN_CASES["traj1-wdls"]
    steps = step_count(case.duration)
    loggers = {}
    logs_s: list[float] = []

    def ours(log: bool) -> float:
        built = build_case_diagram(case, log=log)
        loggers[log] = len(built.loggers)
        simulator = Simulator(built.diagram)
        simulator.Initialize()
        start = time.perf_counter()
        simulator.AdvanceTo((steps + 0.5) * CONTROL_PERIOD_S)
        wall = time.perf_counter() - start
        if log:
            start = time.perf_counter()
            logs = built.collect_logs(simulator.get_context())
            logs_s.append(time.perf_counter() - start)
            if len(logs["t"]) != steps + 1:
                raise RuntimeError(f"expected {steps + 1} samples, got {len(logs['t'])}")
        return wall

    runs = {
        "ours_full_logging": lambda: ours(True),
        "ours_without_loggers": lambda: ours(False),
        "drake_integrator": drake_integrator_run(),
    }
    walls: dict[str, list[float]] = {key: [] for key in runs}
    for repeat in range(repeats + 1):
        for key, run in runs.items():
            wall = run()
            if repeat:  # the first of each is the warm-up
                walls[key].append(wall)
    out = {key: _realtime(walls[key], steps) for key in runs}
    for key, log in (("ours_full_logging", True), ("ours_without_loggers", False)):
        out[key]["loggers"] = loggers[log]
        out[key]["python_callbacks_per_step"] = python_callbacks_per_step(log)
    logged = out["ours_full_logging"]
    logged["logs_s"] = float(np.median(logs_s[1:]))
    logged["realtime_factor_with_logs"] = _realtime(
        [wall + read for wall, read in zip(walls["ours_full_logging"], logs_s[1:], strict=True)], steps
    )["realtime_factor"]
    return out


def python_callbacks_per_step(log: bool) -> float:
    """How many times per period Drake's C++ calls a Python function of the Trajectory 1 Diagram (its
    updates, output ports and cache entries), counted by cProfile as calls whose caller is pydrake."""
    import cProfile
    import pstats

    from pydrake.systems.analysis import Simulator

    from irb_drake.io.cases import step_count
    from irb_drake.sim.builders import build_case_diagram

    case = BUILTIN_CASES["traj1-wdls"]
    steps = step_count(case.duration)
    simulator = Simulator(build_case_diagram(case, log=log).diagram)
    simulator.Initialize()
    profile = cProfile.Profile()
    profile.enable()
    simulator.AdvanceTo((steps + 0.5) * CONTROL_PERIOD_S)
    profile.disable()
    calls = 0
    for *_, callers in pstats.Stats(profile).stats.values():  # type: ignore[attr-defined]
        calls += sum(v[0] for c, v in callers.items() if c[0] == "~" and "pydrake" in c[2])
    return calls / steps


def bench_python_crossing(periods: int = 2000) -> dict:
    """What one call from Drake's C++ into Python costs per period [us], in a system that does nothing else:
    an empty Python periodic update, and a Python output port logged by a ``VectorLogSink`` (against the same
    system's C++ state output port logged)."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder, LeafSystem
    from pydrake.systems.primitives import LogVectorOutput

    def per_period_us(update: bool, port: str | None) -> float:
        system = LeafSystem()
        state = system.DeclareDiscreteState(6)
        if update:
            system.DeclarePeriodicDiscreteUpdateEvent(CONTROL_PERIOD_S, 0.0, lambda context, values: None)
        builder = DiagramBuilder()
        if port == "python":
            out = system.DeclareVectorOutputPort(
                "y", 6, lambda context, output: None, prerequisites_of_calc={system.time_ticket()}
            )
        elif port == "state":
            out = system.DeclareStateOutputPort("y", state)
        builder.AddSystem(system)
        if port:
            LogVectorOutput(out, builder, CONTROL_PERIOD_S)
        simulator = Simulator(builder.Build())
        simulator.Initialize()
        start = time.perf_counter()
        simulator.AdvanceTo((periods + 0.5) * CONTROL_PERIOD_S)
        return (time.perf_counter() - start) / periods * 1e6

    return {
        "update_us": per_period_us(True, None) - per_period_us(False, None),
        "output_port_us": per_period_us(False, "python") - per_period_us(False, "state"),
        "periods": periods,
    }


def drake_integrator_run() -> Callable[[], float]:
    """Drake's C++ ``DifferentialInverseKinematicsIntegrator`` on ``models/irb2000.urdf``, the anchor: a
    function that builds its Diagram, simulates it and returns the wall time [s] of the simulation.

    The same 12 ms, the same 1.5 s of Trajectory 1 (a straight line between its start and end poses,
    from a ``PiecewisePose`` through a small pose source), the joint speed limits, one ``VectorLogSink``.
    """
    from pydrake.common.value import AbstractValue
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.inverse_kinematics import (
        DifferentialInverseKinematicsIntegrator,
        DifferentialInverseKinematicsParameters,
    )
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder, LeafSystem
    from pydrake.systems.primitives import ConstantValueSource, LogVectorOutput
    from pydrake.trajectories import PiecewisePose

    from irb_drake.io.cases import step_count
    from irb_drake.model.kinematics import kinematics
    from irb_drake.model.robot import IRB2000

    case = BUILTIN_CASES["traj1-wdls"]
    steps = step_count(case.duration)
    plant, _, _ = _irb2000_plant()
    start_pose = kinematics(np.array(case.q0))
    rotation = RotationMatrix(start_pose.R)
    path = PiecewisePose.MakeLinear(
        [0.0, case.duration],
        [RigidTransform(rotation, start_pose.p_m), RigidTransform(rotation, start_pose.p_m + np.array(case.dp))],
    )

    class PoseSource(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareAbstractOutputPort("X_AE", lambda: AbstractValue.Make(RigidTransform()), self._calc)

        def _calc(self, context, output):
            output.set_value(path.GetPose(context.get_time()))

    params = DifferentialInverseKinematicsParameters(6, 6)
    params.set_time_step(CONTROL_PERIOD_S)
    params.set_joint_velocity_limits((-IRB2000.speed_limits, IRB2000.speed_limits))

    def run() -> float:
        builder = DiagramBuilder()
        source = builder.AddSystem(PoseSource())
        integrator = builder.AddSystem(
            DifferentialInverseKinematicsIntegrator(plant, plant.GetFrameByName("tool0"), CONTROL_PERIOD_S, params)
        )
        builder.Connect(source.get_output_port(), integrator.GetInputPort("X_AE_desired"))
        use_state = builder.AddSystem(ConstantValueSource(AbstractValue.Make(False)))
        builder.Connect(use_state.get_output_port(), integrator.GetInputPort("use_robot_state"))
        LogVectorOutput(integrator.get_output_port(), builder, CONTROL_PERIOD_S)
        simulator = Simulator(builder.Build())
        integrator.SetPositions(integrator.GetMyMutableContextFromRoot(simulator.get_mutable_context()), case.q0)
        simulator.Initialize()
        start = time.perf_counter()
        simulator.AdvanceTo((steps + 0.5) * CONTROL_PERIOD_S)
        return time.perf_counter() - start

    return run


def bench_start(repeats: int = 3) -> dict:
    """Wall times [s] of ``irb-drake run traj1-wdls`` and of a bare ``import pydrake.systems``, each in a new
    process, taking turns: the medians of ``repeats`` each, and their difference."""
    import subprocess
    import sys
    import tempfile

    times: dict[str, list[float]] = {"run_s": [], "pydrake_import_s": []}
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(repeats):
            run = [sys.executable, "-m", "irb_drake.cli", "run", "traj1-wdls", "--out", str(Path(tmp) / f"r{repeat}")]
            for key, command in (
                ("run_s", run),
                ("pydrake_import_s", [sys.executable, "-c", "import pydrake.systems"]),
            ):
                start = time.perf_counter()
                subprocess.run(command, check=True, capture_output=True)
                times[key].append(time.perf_counter() - start)
    result = {key: float(np.median(values)) for key, values in times.items()}
    result["over_pydrake_import_s"] = result["run_s"] - result["pydrake_import_s"]
    result["repeats"] = repeats
    return result


def bench_batch(runs: int = 10_000, *, serial_chain: bool = False) -> dict:
    """Wall time of ``runs`` Trajectory-1-sized runs (random epsilon, lambda_max, w_min) in the batch engine: on
    the IRb 2000's closed form, or with ``serial_chain`` on the same arm as any arm runs, the compiled serial
    chain that :class:`~irb_drake.model.plant_kinematics.PlantKinematics` reads from its plant."""
    from irb_drake.loop.batch import simulate_batch
    from irb_drake.model.kinematics import IRB2000_KINEMATICS

    model = IRB2000_KINEMATICS
    if serial_chain:
        from irb_drake.model.plant_kinematics import PlantKinematics

        model = PlantKinematics.from_plant(*_irb2000_plant())

    base = BUILTIN_CASES["traj1-wdls"]
    rng = np.random.default_rng(0)
    cases = [
        base.replace(
            name=f"run{i}",
            ik=dataclasses.replace(
                base.ik,
                epsilon=float(rng.uniform(0.01, 0.1)),
                lambda_max=float(rng.uniform(0.0, 0.1)),
                w_min=float(rng.uniform(0.0, 1.0)),
            ),
        )
        for i in range(runs)
    ]
    start = time.perf_counter()
    result = simulate_batch(cases, record=("qdot", "translation_error"), model=model)
    wall = time.perf_counter() - start
    finite = bool(np.isfinite(result.logs["qdot"]).all())
    cycles = runs * (len(result.logs["t"]))
    return {
        "runs": runs,
        "threads": engine_threads(),
        "wall_s": wall,
        "runs_per_s": runs / wall,
        "cycles_per_s": cycles / wall,
        "all_finite": finite,
    }


def run_benchmarks(progress=print, *, start_times: bool = True) -> dict:
    """Every measurement of ``docs/benchmarks.md``, anchors included, in one run (the layout is in the README)."""
    progress("benchmark: per-cycle cost ...")
    cycle = bench_cycle()
    progress("benchmark: diagram real-time factors, ours and Drake's integrator ...")
    realtime = bench_realtime()
    crossing = bench_python_crossing()
    progress("benchmark: batch engine, closed form and serial chain ...")
    batch = bench_batch()
    batch_chain = bench_batch(serial_chain=True)
    progress("benchmark: flops of one cycle, counted on the uncompiled law ...")
    results = {
        "machine": machine_description(),
        "cycle": cycle,
        "realtime": realtime,
        "batch": batch,
        "batch_serial_chain": batch_chain,
    }
    results["python_crossing"] = crossing  # before the flops: the README's key order
    results["flops"] = count_cycle_flops()
    results["kernel_vs_peak"] = kernel_vs_peak(results["flops"]["total"], batch, results["machine"]["cpu_mhz"])
    if start_times:
        progress("benchmark: a run's start in a new process, against a bare import of pydrake ...")
        results["start"] = bench_start()
    return results


def kernel_vs_peak(flops: int, batch: dict, cpu_mhz: float | None) -> dict:
    """The compiled kernel's time per cycle and core, in the batch engine's loop (no Python between cycles;
    the servo and the logs' writes besides the counted law), against the time its flops need at this core's
    peak scalar rate."""
    if not cpu_mhz:
        return {"cpu_mhz": None}
    peak = cpu_mhz * 1e6 * SCALAR_FLOPS_PER_CYCLE
    limit_us = flops / peak * 1e6
    kernel_us = batch["threads"] / batch["cycles_per_s"] * 1e6
    return {
        "cpu_mhz": cpu_mhz,
        "scalar_flops_per_cycle": SCALAR_FLOPS_PER_CYCLE,
        "peak_gflops": peak / 1e9,
        "limit_us": limit_us,
        "kernel_us": kernel_us,
        "ratio": kernel_us / limit_us,
    }


def _verdict(ok: bool) -> str:
    return "met" if ok else "not met"


def benchmarks_markdown(r: dict) -> str:
    m, c, rt, b = r["machine"], r["cycle"], r["realtime"], r["batch"]
    drake = c["drake_differential_ik"]["median_us"]
    ours = c["ours"]["median_us"]
    logged, anchor = rt["ours_full_logging"], rt["drake_integrator"]
    realtime_target = TARGETS["realtime_multiple_of_drake_integrator"] * anchor["realtime_factor"]
    lines = [
        "# Benchmarks",
        "",
        "Generated by `irb-drake bench`; every number is measured in one run, on this machine:",
        "",
        f"* CPU: {m['cpu']}, {m['cores']} cores; {m['os']}",
        f"* Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, Drake {m['drake']}; the engine "
        f"{m['engine']} (Cython, at install), {m['engine_threads']} threads",
        "",
        "## One control cycle",
        "",
        "Kinematics, Jacobian, wrist weighting, feedback term, DLS solve by Cholesky, both singular-value "
        f"estimates and the command limits (weighted DLS, two estimates), on the {c['ours']['configurations']} "
        "configurations of a Trajectory 1 run, each call timed on its own, implementations interleaved "
        "(in a new random order each time), "
        f"{c['ours']['calls']} calls each. The paper's controller ran one cycle per {PAPER_BUDGET_S * 1e3:g} ms "
        f"period; the parts of it the paper counts sum to {sum(PAPER_FLOPS.values())} flops (below).",
        "",
        "| implementation | median [us] | 99th percentile [us] | share of the period | vs Drake's QP |",
        "|---|---|---|---|---|",
    ]
    labels = {
        "ours": "the cycle as the LeafSystem calls it (`DampedLeastSquares.step`: one compiled call, wrapped)",
        "closed_loop_step": "the compiled closed-loop step alone (`closed_loop_step`: kinematics, cycle, servo)",
        "generic_cycle": "the same for any arm (`step` with the `PlantKinematics` of the IRb 2000's URDF)",
        "plant_kinematics": "of which the pose and Jacobian (`PlantKinematics.pose_and_jacobian`: "
        f"{c['plant_kinematics'].get('source', 'MultibodyPlant')})",
        "drake_differential_ik": "Drake `DoDifferentialInverseKinematics` (C++ QP, from Python)",
    }
    for name, label in labels.items():
        s = c[name]
        lines.append(
            f"| {label} | {s['median_us']:.1f} | {s['p99_us']:.1f} | {s['median_us'] * 1e-6 / PAPER_BUDGET_S:.2%} "
            f"| {s['median_us'] / drake:.2f}x |"
        )
    if "flops" in r:
        f, k = r["flops"], r.get("kernel_vs_peak", {})
        lines += [
            "",
            "## Floating-point operations per cycle",
            "",
            f"Counted by an {f['method']}, over the {f['cycles_counted']} cycles of `{f['case']}`: the median, "
            f"the range in brackets; besides, {f['trig_calls']} sines and cosines (kinematics). Counted as the paper "
            "counts: without the additions that start a sum at zero (`s = 0.0; s += ...`; the paper counts an inner "
            "product of n terms as n products and n - 1 additions) and without the estimates' square roots of "
            "sigma_hat^2 (the paper keeps the squares, eq. 12). The rest of the law (weighting, damping, feedback, "
            f"limits, the fault gate) is in none of the paper's counts, and {sum(PAPER_FLOPS.values())} is our sum "
            "of its four, not a total it states.",
            "",
            "| part | ours | ours, as the paper counts (sum starts, estimates' roots) | the paper (Section IV) |",
            "|---|---|---|---|",
            *(
                f"| {_PART_LABELS[part]} | {f[part]} [{f[part + '_range'][0]}-{f[part + '_range'][1]}] "
                f"| {f['as_the_paper_counts'][part]} ({f['accumulator_starts'][part]}, "
                f"{f['estimate_square_roots'][part]}) | {PAPER_FLOPS.get(part, 'not counted')} |"
                for part in PARTS
            ),
            f"| the four parts the paper counts | {sum(f[p] for p in PAPER_FLOPS)} "
            f"| {sum(f['as_the_paper_counts'][p] for p in PAPER_FLOPS)} | {sum(PAPER_FLOPS.values())} (our sum) |",
            f"| total | {f['total']} | {sum(f['as_the_paper_counts'].values())} | |",
            "",
        ]
        if k.get("cpu_mhz"):
            lines.append(
                f"At {k['cpu_mhz']:.0f} MHz and {k['scalar_flops_per_cycle']} scalar flops per clock, a core's peak "
                f"is {k['peak_gflops']:.1f} GFLOP/s: {f['total']} flops take at least {k['limit_us']:.3f} us. In the "
                f"batch engine's compiled loop a cycle takes {k['kernel_us']:.2f} us per core ({b['threads']} "
                f"threads), {k['ratio']:.0f}x that limit."
            )
    names = {
        "ours_full_logging": "ours, full logging",
        "ours_without_loggers": "ours, no loggers",
        "drake_integrator": "Drake's integrator, one logger",
    }
    lines += [
        "",
        "## The Trajectory 1 Diagram, and Drake's integrator",
        "",
        f"{logged['steps'] * CONTROL_PERIOD_S:g} s of simulated time ({logged['steps']} periods), median and "
        f"range of {logged['repeats']} runs after one warm-up each, the {len(names)} diagrams below taking turns. "
        "Full logging means `build_case_diagram`'s "
        f"{logged['loggers']} `VectorLogSink` ({'one' if logged['loggers'] == 1 else 'each'} on the stacked "
        f"telemetry of its {len(TELEMETRY_PORTS)} systems), which holds {len(LOGGED_SIGNALS) - len(AFTER_THE_RUN)} "
        f"of the {len(LOGGED_SIGNALS)} logged signals; the other {len(AFTER_THE_RUN)} "
        f"({', '.join(f'`{name}`' for name in AFTER_THE_RUN)}) are computed from the log after the run. "
        "Drake's `DifferentialInverseKinematicsIntegrator` runs on "
        "`models/irb2000.urdf` at the same period, along the same line, with one `VectorLogSink`. Each wall time "
        "is the Simulator's `AdvanceTo` alone, ours as Drake's; reading our log into its named signals, the "
        f"{len(AFTER_THE_RUN)} computed after the run included, took {logged['logs_s'] * 1e3:.1f} ms more "
        f"(median), which makes the real-time factor with full logging {logged['realtime_factor_with_logs']:.0f}x "
        f"({logged['realtime_factor_with_logs'] / anchor['realtime_factor']:.2f}x Drake's).",
        "",
        "| diagram | wall time [ms] | per step [us] | real-time factor (range) |",
        "|---|---|---|---|",
    ]
    for key, label in names.items():
        s = rt[key]
        low, high = s["realtime_factor_range"]
        lines.append(
            f"| {label} | {s['wall_s'] * 1e3:.1f} | {s['per_step_us']:.0f} | {s['realtime_factor']:.0f}x "
            f"({low:.0f}x-{high:.0f}x) |"
        )
    lines += [
        "",
        f"Drake calls a Python function (an update, an output port, a cache entry) "
        f"{logged['python_callbacks_per_step']:.1f} times per period with full logging, "
        f"{rt['ours_without_loggers']['python_callbacks_per_step']:.1f} times without loggers (counted by cProfile).",
    ]
    if "python_crossing" in r:
        crossing = r["python_crossing"]
        lines[-1] += (
            f" In a system that does nothing else, an empty Python update costs {crossing['update_us']:.1f} us per "
            f"period and a logged Python output port {crossing['output_port_us']:.1f} us (over "
            f"{crossing['periods']} periods each)."
        )
    lines += [
        "",
        "## Batch engine",
        "",
        f"{b['runs']:,} Trajectory-1 runs (weighted DLS, random epsilon, lambda_max, w_min), compiled, in parallel "
        f"over runs: {b['wall_s']:.2f} s, {b['runs_per_s']:,.0f} runs/s, {b['cycles_per_s']:,.0f} control cycles/s; "
        f"all commands finite: {b['all_finite']}.",
        "",
    ]
    if "batch_serial_chain" in r:
        bc = r["batch_serial_chain"]
        lines += [
            f"The same runs on the arm as any arm runs (its compiled serial chain, read from the IRb 2000's URDF "
            f"through `PlantKinematics`): {bc['wall_s']:.2f} s, {bc['cycles_per_s']:,.0f} control cycles/s; all "
            f"commands finite: {bc['all_finite']}.",
            "",
        ]
    generic = c["generic_cycle"]["median_us"]
    lines += [
        "## Against the targets",
        "",
        "| target | measured | |",
        "|---|---|---|",
        f"| the cycle <= {TARGETS['cycle_fraction_of_drake']:g}x Drake's QP | {ours / drake:.3f}x "
        f"| {_verdict(ours <= TARGETS['cycle_fraction_of_drake'] * drake)} |",
        f"| full logging >= {TARGETS['realtime_multiple_of_drake_integrator']:g}x Drake's integrator's real-time "
        f"factor | {logged['realtime_factor'] / anchor['realtime_factor']:.3f}x "
        f"| {_verdict(logged['realtime_factor'] >= realtime_target)} |",
        f"| the cycle of any arm, with its plant, <= {TARGETS['generic_cycle_fraction_of_drake']:g}x Drake's QP "
        f"| {generic / drake:.3f}x | {_verdict(generic <= TARGETS['generic_cycle_fraction_of_drake'] * drake)} |",
        f"| batch >= {TARGETS['batch_cycles_per_s']:,.0f} control cycles/s | {b['cycles_per_s']:,.0f} "
        f"| {_verdict(b['cycles_per_s'] >= TARGETS['batch_cycles_per_s'])} |",
    ]
    if "batch_serial_chain" in r:
        bc = r["batch_serial_chain"]
        lines.append(
            f"| batch, any arm (a serial chain) >= {TARGETS['batch_serial_chain_cycles_per_s']:,.0f} control "
            f"cycles/s | {bc['cycles_per_s']:,.0f} "
            f"| {_verdict(bc['cycles_per_s'] >= TARGETS['batch_serial_chain_cycles_per_s'])} |"
        )
    if "start" in r:
        st, limit = r["start"], TARGETS["start_over_pydrake_import_s"]
        over = st["over_pydrake_import_s"]
        lines.append(
            "| `irb-drake run traj1-wdls` in a new process, the first after an install as any later one: "
            f"<= {limit:g} s more than a bare `import pydrake.systems` | {st['run_s']:.2f} s against "
            f"{st['pydrake_import_s']:.2f} s: {over:.2f} s more | {_verdict(over <= limit)} |"
        )
    lines += ["", "Reproduce: `irb-drake bench --markdown docs/benchmarks.md --json runs/bench.json`.", ""]
    return "\n".join(lines)
