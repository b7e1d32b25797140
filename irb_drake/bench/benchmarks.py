"""``irb-drake bench``: what the controller costs per cycle, and how fast the diagram runs.

Measured in one process, each against an anchor measured in the same run: the cycle (as the LeafSystem calls
it, the closed-loop step alone, any arm's) against Drake's ``DoDifferentialInverseKinematics``; the Trajectory 1
Diagram's real-time factor against Drake's integrator's; the batch engine's rate; the flops of a cycle against
the paper's counts (Section IV: one cycle per 12 ms on a 25 MHz Motorola 68040).  ``docs/benchmarks.md`` says
how each is measured, beside the numbers (:mod:`irb_drake.bench.report`).
"""

from __future__ import annotations

import dataclasses
import os
import time

import numpy as np

from irb_drake.bench.cycle_cost import bench_cycle, irb2000_plant
from irb_drake.bench.flop_count import count_cycle_flops
from irb_drake.bench.realtime import bench_python_crossing, bench_realtime, bench_start
from irb_drake.bench.report import kernel_vs_peak
from irb_drake.compiled import engine_threads
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.io.machine import machine_description


def bench_batch(runs: int = 10_000, *, serial_chain: bool = False) -> dict:
    """Wall time of ``runs`` Trajectory-1-sized runs (random epsilon, lambda_max, w_min) in the batch engine: on
    the IRb 2000's closed form, or with ``serial_chain`` on the same arm as any arm runs, the compiled serial
    chain that :class:`~irb_drake.model.plant_kinematics.PlantKinematics` reads from its plant."""
    from irb_drake.loop.batch import simulate_batch
    from irb_drake.model.kinematics import IRB2000_KINEMATICS

    model = IRB2000_KINEMATICS
    if serial_chain:
        from irb_drake.model.plant_kinematics import PlantKinematics

        model = PlantKinematics.from_plant(*irb2000_plant())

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


#: ``--quick``: the repeats of the cycle and of the Diagrams, and the batch's runs, a quick run takes.
QUICK = {"cycle_repeats": 2, "realtime_repeats": 2, "batch_runs": 1000}


def run_benchmarks(progress=print, *, start_times: bool = True, quick: bool = False) -> dict:
    """Every measurement of ``docs/benchmarks.md``, anchors included, in one run (the layout is in
    ``docs/cli.md``), with the machine's load average (1, 5, 15 min) when it starts: the numbers are a quiet
    machine's only where it is low."""
    load = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    progress("benchmark: per-cycle cost ...")
    cycle = bench_cycle(QUICK["cycle_repeats"]) if quick else bench_cycle()
    progress("benchmark: diagram real-time factors, ours and Drake's integrator ...")
    realtime = bench_realtime(QUICK["realtime_repeats"]) if quick else bench_realtime()
    crossing = bench_python_crossing()
    progress("benchmark: batch engine, closed form and serial chain ...")
    runs = QUICK["batch_runs"] if quick else 10_000
    batch = bench_batch(runs)
    batch_chain = bench_batch(runs, serial_chain=True)
    progress("benchmark: flops of one cycle, counted on the uncompiled law ...")
    results = {
        "machine": {**machine_description(), "load_average": load, "quick": quick},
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
