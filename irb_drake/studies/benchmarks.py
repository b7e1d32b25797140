"""``irb-drake bench``: what the controller costs per cycle, and how fast the diagram runs.

Measured in one process, on the configurations of a Trajectory 1 run:

* per control cycle (kinematics + Jacobian + weighting + DLS solve + both
  estimates + limiting): the compiled cycle as the LeafSystem calls it
  (:func:`irb_drake.control.cycle.ik_cycle`, through its Python wrapper), the
  compiled closed-loop step alone (:func:`irb_drake.loop.closed_loop.closed_loop_step`),
  and Drake's ``DoDifferentialInverseKinematics`` (a QP); calls interleaved,
  each timed on its own, median and 99th percentile;
* the Trajectory 1 Diagram's real-time factor (simulated / wall time), with and
  without its loggers;
* the batch engine: 10,000 Trajectory-1 runs at once.

The paper's budget is the reference: one 12 ms period per cycle, about 800
flops on a 25 MHz Motorola 68040 (127 kinematics and Jacobian, 466 DLS solve,
92 sigma6 estimate, 115 sigma5 estimate).
"""

from __future__ import annotations

import dataclasses
import os
import platform
import time
from pathlib import Path

import numpy as np

from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.io.log_signals import LOGGED_SIGNALS
from irb_drake.model.robot import CONTROL_PERIOD_S

PAPER_BUDGET_S = CONTROL_PERIOD_S
PAPER_FLOPS = {"kinematics and Jacobian": 127, "DLS solve": 466, "sigma6 estimate": 92, "sigma5 estimate": 115}
TARGETS = {"cycle_median_us": 25.0, "fraction_of_drake": 0.5, "realtime_factor": 100.0, "batch_10k_s": 10.0}


def machine_description() -> dict:
    """CPU, cores and the versions that matter for these numbers."""
    from importlib.metadata import PackageNotFoundError, version

    import numba
    import scipy

    try:
        drake_version = version("drake")
    except PackageNotFoundError:
        drake_version = "unknown"

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "drake": drake_version,
        "os": f"{platform.system()} {platform.release()}",
    }


def _stats(times_s) -> dict:
    us = np.asarray(times_s) * 1e6
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)), "calls": int(us.size)}


def bench_cycle(repeats: int = 20) -> dict:
    """Per-cycle cost of the cycle and of Drake's QP on the configurations of a Trajectory 1 (WDLS) run."""
    from irb_drake.control import layout
    from irb_drake.control.cycle import ik_cycle, start_estimate
    from irb_drake.loop.closed_loop import closed_loop_step
    from irb_drake.model.kinematics import IRB2000_KINEMATICS as model
    from irb_drake.model.kinematics import kinematics
    from irb_drake.motion.blended_line import desired_motion
    from irb_drake.sim.simulation import run_case
    from irb_drake.studies.baselines.drake_diffik import DrakeDifferentialIK

    case = BUILTIN_CASES["traj1-wdls"]
    logs = run_case(case).logs
    settings = case.ik.cycle_settings()
    q0 = np.array(case.q0)
    pose0 = kinematics(q0)
    R_d = pose0.R
    p_d, v_d = desired_motion(logs["t"], pose0.p_m, case.dp, case.duration, case.blend)  # the run's inputs
    estimates, est = [], start_estimate(q0, settings, model)  # the estimate of every sample: replay the run
    for k in range(len(logs["t"])):
        estimates.append(est)
        est = ik_cycle(logs["q"][k], p_d[k], R_d, v_d[k], est, settings, model, CONTROL_PERIOD_S).estimate
    drake = DrakeDifferentialIK()
    n = model.num_joints
    est_out, out = np.empty(layout.estimate_size(n)), np.empty(layout.output_size(n))
    applied, saturated, clamped = np.empty(n), np.empty(n, bool), np.empty(n, bool)
    limits = (model.lower_limits_rad, model.upper_limits_rad, model.speed_limits_rad_s)

    def step(k):
        closed_loop_step(
            logs["q"][k], p_d[k], R_d, v_d[k], estimates[k], settings, model.geometry, *limits, CONTROL_PERIOD_S,
            est_out, out, applied, saturated, clamped,
        )  # fmt: skip

    methods = {
        "cycle": lambda k: ik_cycle(logs["q"][k], p_d[k], R_d, v_d[k], estimates[k], settings, model, CONTROL_PERIOD_S),
        "closed_loop_step": step,
        "drake_differential_ik": lambda k: drake(logs["q"][k], v_d[k]),
    }
    times = {name: [] for name in methods}
    for _ in range(repeats):
        for k in range(len(logs["t"])):
            for name, call in methods.items():
                start = time.perf_counter()
                call(k)
                times[name].append(time.perf_counter() - start)
    return {name: {**_stats(t), "configurations": len(logs["t"])} for name, t in times.items()}


def bench_realtime(repeats: int = 5) -> dict:
    """Real-time factor of the Trajectory 1 Diagram (1.5 s simulated), median of ``repeats`` runs."""
    from pydrake.systems.analysis import Simulator

    from irb_drake.io.cases import step_count
    from irb_drake.sim.builders import build_case_diagram
    from irb_drake.sim.simulation import simulate

    case = BUILTIN_CASES["traj1-wdls"]
    steps = step_count(case.duration)
    out = {}
    for log in (True, False):
        walls = []
        for _ in range(repeats + 1):  # the first run warms caches up and is not counted
            built = build_case_diagram(case, log=log)
            start = time.perf_counter()
            if log:
                simulate(built, steps)
            else:
                simulator = Simulator(built.diagram)
                simulator.Initialize()
                simulator.AdvanceTo((steps + 0.5) * CONTROL_PERIOD_S)
            walls.append(time.perf_counter() - start)
        wall = float(np.median(walls[1:]))
        out[f"{'with' if log else 'without'}_loggers"] = {
            "wall_s": wall,
            "realtime_factor": steps * CONTROL_PERIOD_S / wall,
            "per_step_us": wall / steps * 1e6,
            "steps": steps,
            "repeats": repeats,
        }
    return out


def bench_batch(runs: int = 10_000) -> dict:
    """Wall time of ``runs`` Trajectory-1-sized runs (random epsilon, lambda_max, w_min) in the batch engine."""
    from irb_drake.loop.closed_loop import simulate_batch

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
    result = simulate_batch(cases, record=("qdot", "translation_error"))
    wall = time.perf_counter() - start
    finite = bool(np.isfinite(result.logs["qdot"]).all())
    return {"runs": runs, "wall_s": wall, "runs_per_s": runs / wall, "all_finite": finite}


def run_benchmarks(progress=print) -> dict:
    progress("benchmark: per-cycle cost ...")
    cycle = bench_cycle()
    progress("benchmark: diagram real-time factor ...")
    realtime = bench_realtime()
    progress("benchmark: batch engine ...")
    batch = bench_batch()
    return {"machine": machine_description(), "cycle": cycle, "realtime": realtime, "batch": batch}


def _verdict(ok: bool) -> str:
    return "met" if ok else "not met"


def benchmarks_markdown(r: dict) -> str:
    m, c, rt, b = r["machine"], r["cycle"], r["realtime"], r["batch"]
    drake = c["drake_differential_ik"]["median_us"]
    ours = c["cycle"]["median_us"]
    logged = rt["with_loggers"]
    lines = [
        "# Benchmarks",
        "",
        "Generated by `irb-drake bench`; the numbers are measured, on this machine:",
        "",
        f"* CPU: {m['cpu']}, {m['cores']} cores; {m['os']}",
        f"* Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, numba {m['numba']}, Drake {m['drake']}",
        "",
        "## One control cycle",
        "",
        "Kinematics, Jacobian, wrist weighting, feedback term, DLS solve by Cholesky, both singular-value "
        f"estimates and the command limits (weighted DLS, two estimates), on the {c['cycle']['configurations']} "
        "configurations of a Trajectory 1 run, each call timed on its own, implementations interleaved. The "
        f"paper's budget was one period, {PAPER_BUDGET_S * 1e3:g} ms, for about {sum(PAPER_FLOPS.values())} "
        f"flops ({', '.join(f'{k} {v}' for k, v in PAPER_FLOPS.items())}).",
        "",
        "| implementation | median [us] | 99th percentile [us] | share of the 12 ms period | vs Drake's QP |",
        "|---|---|---|---|---|",
    ]
    labels = {
        "cycle": "the cycle as the LeafSystem calls it (`ik_cycle`, compiled, with its Python wrapper)",
        "closed_loop_step": "the compiled closed-loop step alone (`closed_loop_step`: kinematics, cycle, servo)",
        "drake_differential_ik": "Drake `DoDifferentialInverseKinematics` (C++ QP, from Python)",
    }
    for name, label in labels.items():
        s = c[name]
        lines.append(
            f"| {label} | {s['median_us']:.1f} | {s['p99_us']:.1f} | {s['median_us'] * 1e-6 / PAPER_BUDGET_S:.2%} "
            f"| {s['median_us'] / drake:.2f}x |"
        )
    lines += [
        "",
        "## The Trajectory 1 Diagram",
        "",
        f"{logged['steps'] * CONTROL_PERIOD_S:g} s of simulated time ({logged['steps']} periods), median of "
        f"{logged['repeats']} runs after one warm-up; with loggers means the {len(LOGGED_SIGNALS)} "
        "`VectorLogSink`s of `build_case_diagram`.",
        "",
        "| loggers | wall time [ms] | per step [us] | real-time factor |",
        "|---|---|---|---|",
    ]
    for key, s in rt.items():
        lines.append(
            f"| {key.split('_')[0]} | {s['wall_s'] * 1e3:.1f} | {s['per_step_us']:.0f} | {s['realtime_factor']:.0f}x |"
        )
    lines += [
        "",
        "## Batch engine",
        "",
        f"{b['runs']:,} Trajectory-1 runs (weighted DLS, random epsilon, lambda_max, w_min), compiled, in parallel "
        f"over runs: {b['wall_s']:.2f} s, {b['runs_per_s']:,.0f} runs/s; all commands finite: {b['all_finite']}.",
        "",
        "## Against the targets",
        "",
        "| target | measured | |",
        "|---|---|---|",
        f"| cycle median <= {TARGETS['cycle_median_us']:g} us | {ours:.1f} us "
        f"| {_verdict(ours <= TARGETS['cycle_median_us'])} |",
        f"| at most {TARGETS['fraction_of_drake']:g} of Drake's QP ({drake:.1f} us) | {ours / drake:.2f}x "
        f"| {_verdict(ours <= TARGETS['fraction_of_drake'] * drake)} |",
        f"| Trajectory 1 Diagram with logging >= {TARGETS['realtime_factor']:g}x real time "
        f"| {logged['realtime_factor']:.0f}x | {_verdict(logged['realtime_factor'] >= TARGETS['realtime_factor'])} |",
        f"| {b['runs']:,} runs in the batch engine <= {TARGETS['batch_10k_s']:g} s | {b['wall_s']:.2f} s "
        f"| {_verdict(b['wall_s'] <= TARGETS['batch_10k_s'])} |",
        "",
        "Reproduce: `irb-drake bench --markdown docs/benchmarks.md --json runs/bench.json`.",
        "",
    ]
    return "\n".join(lines)
