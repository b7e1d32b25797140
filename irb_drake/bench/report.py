"""``docs/benchmarks.md``: the bench's measurements against its targets, and the kernel against its flop limit."""

from __future__ import annotations

from irb_drake.bench.flop_count import PAPER_FLOPS, PARTS
from irb_drake.io.log_signals import LOGGED_SIGNALS
from irb_drake.io.report_template import render, table_rows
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
    "cycle_fraction_of_drake": 0.03,  # the cycle as the LeafSystem calls it, against DoDifferentialInverseKinematics
    "realtime_multiple_of_drake_integrator": 3.0,  # the case Diagram with full logging, against Drake's integrator
    "generic_cycle_fraction_of_drake": 0.1,  # the same for any arm, with the user's plant
    "batch_cycles_per_s": 3_000_000.0,  # on the machine's cores (2 for CI): about 5.5x the kernel's flop limit
    "batch_serial_chain_cycles_per_s": 1_500_000.0,  # any arm: a serial chain read from its plant
    # `irb-drake run traj1-wdls --no-figure` in a new process, over a bare `import pydrake.systems` in a new
    # process: the same for the first run after an install and any later one (nothing compiles at run time)
    "start_over_pydrake_import_s": 0.8,
}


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
    """``docs/benchmarks.md`` of the bench's results ``r`` (the template ``irb_drake/io/templates/benchmarks.md``):
    the machine, each measurement's section, the targets."""
    m, c, rt, b = r["machine"], r["cycle"], r["realtime"], r["batch"]
    logged, anchor = rt["ours_full_logging"], rt["drake_integrator"]
    crossing = r.get("python_crossing")
    serial = r.get("batch_serial_chain")
    return render(
        "benchmarks.md",
        **{field: m[field] for field in ("cpu", "cores", "os", "python", "numpy", "scipy", "drake", "engine")},
        engine_threads=m["engine_threads"],
        load_average=f"; load average {m['load_average'][0]:.2f} (1 min) when the run started"
        if m.get("load_average")
        else "",
        configurations=c["ours"]["configurations"],
        calls=c["ours"]["calls"],
        paper_period_ms=f"{PAPER_BUDGET_S * 1e3:g}",
        paper_flops=sum(PAPER_FLOPS.values()),
        cycle_rows=table_rows(cycle_rows(r)),
        flops_section=_flops_section(r),
        simulated_s=f"{logged['steps'] * CONTROL_PERIOD_S:g}",
        steps=logged["steps"],
        repeats=logged["repeats"],
        diagram_count=len(_DIAGRAMS),
        loggers=logged["loggers"],
        logger_each="one" if logged["loggers"] == 1 else "each",
        systems=len(TELEMETRY_PORTS),
        signals_logged=len(LOGGED_SIGNALS) - len(AFTER_THE_RUN),
        signals=len(LOGGED_SIGNALS),
        signals_after=len(AFTER_THE_RUN),
        signals_after_names=", ".join(f"`{name}`" for name in AFTER_THE_RUN),
        logs_ms=f"{logged['logs_s'] * 1e3:.1f}",
        realtime_with_logs=f"{logged['realtime_factor_with_logs']:.0f}",
        realtime_with_logs_over_drake=f"{logged['realtime_factor_with_logs'] / anchor['realtime_factor']:.2f}",
        diagram_rows=table_rows(diagram_rows(r)),
        callbacks_logged=f"{logged['python_callbacks_per_step']:.1f}",
        callbacks_unlogged=f"{rt['ours_without_loggers']['python_callbacks_per_step']:.1f}",
        python_crossing=" In a system that does nothing else, an empty Python update costs "
        f"{crossing['update_us']:.1f} us per period and a logged Python output port "
        f"{crossing['output_port_us']:.1f} us (over {crossing['periods']} periods each)."
        if crossing
        else "",
        runs=f"{b['runs']:,}",
        batch_wall_s=f"{b['wall_s']:.2f}",
        runs_per_s=f"{b['runs_per_s']:,.0f}",
        cycles_per_s=f"{b['cycles_per_s']:,.0f}",
        batch_finite=b["all_finite"],
        serial_chain=f"The same runs on the arm as any arm runs (its compiled serial chain, read from the IRb 2000's "
        f"URDF through `PlantKinematics`): {serial['wall_s']:.2f} s, {serial['cycles_per_s']:,.0f} control "
        f"cycles/s; all commands finite: {serial['all_finite']}.\n\n"
        if serial
        else "",
        target_rows=table_rows(target_rows(r)),
    )


#: The Diagrams of the real-time table, by their key in the results.
_DIAGRAMS = {
    "ours_full_logging": "ours, full logging",
    "ours_without_loggers": "ours, no loggers",
    "drake_integrator": "Drake's integrator, one logger",
}


def cycle_rows(r: dict) -> list[tuple[str, ...]]:
    """A row per implementation of the cycle: its median and 99th percentile [us], its share of the paper's
    period, and its time against Drake's QP."""
    c = r["cycle"]
    drake = c["drake_differential_ik"]["median_us"]
    labels = {
        "ours": "the cycle as the LeafSystem calls it (`DampedLeastSquares.step`: one compiled call, wrapped)",
        "closed_loop_step": "the compiled closed-loop step alone (`closed_loop_step`: kinematics, cycle, servo)",
        "generic_cycle": "the same for any arm (`step` with the `PlantKinematics` of the IRb 2000's URDF)",
        "plant_kinematics": "of which the pose and Jacobian (`PlantKinematics.pose_and_jacobian`: "
        f"{c['plant_kinematics'].get('source', 'MultibodyPlant')})",
        "drake_differential_ik": "Drake `DoDifferentialInverseKinematics` (C++ QP, from Python)",
    }
    return [
        (
            label,
            f"{c[name]['median_us']:.1f}",
            f"{c[name]['p99_us']:.1f}",
            f"{c[name]['median_us'] * 1e-6 / PAPER_BUDGET_S:.2%}",
            f"{c[name]['median_us'] / drake:.2f}x",
        )
        for name, label in labels.items()
    ]


def _flops_section(r: dict) -> str:
    """The flops of a cycle, as counted and as the paper counts, and the kernel's flop limit (none without a
    count)."""
    if "flops" not in r:
        return ""
    f, k, b = r["flops"], r.get("kernel_vs_peak", {}), r["batch"]
    part_rows = [
        (
            _PART_LABELS[part],
            f"{f[part]} [{f[part + '_range'][0]}-{f[part + '_range'][1]}]",
            f"{f['as_the_paper_counts'][part]} ({f['accumulator_starts'][part]}, {f['estimate_square_roots'][part]})",
            PAPER_FLOPS.get(part, "not counted"),
        )
        for part in PARTS
    ]
    part_rows += [
        (
            "the four parts the paper counts",
            sum(f[p] for p in PAPER_FLOPS),
            sum(f["as_the_paper_counts"][p] for p in PAPER_FLOPS),
            f"{sum(PAPER_FLOPS.values())} (our sum)",
        ),
    ]
    limit = (
        f"\n\nAt {k['cpu_mhz']:.0f} MHz and {k['scalar_flops_per_cycle']} scalar flops per clock, a core's peak is "
        f"{k['peak_gflops']:.1f} GFLOP/s: {f['total']} flops take at least {k['limit_us']:.3f} us. In the batch "
        f"engine's compiled loop a cycle takes {k['kernel_us']:.2f} us per core ({b['threads']} threads), "
        f"{k['ratio']:.0f}x that limit."
        if k.get("cpu_mhz")
        else ""
    )
    return render(
        "benchmarks_flops.md",
        method=f["method"],
        cycles_counted=f["cycles_counted"],
        case=f["case"],
        trig_calls=f["trig_calls"],
        paper_flops=sum(PAPER_FLOPS.values()),
        part_rows=table_rows(part_rows) + f"\n| total | {f['total']} | {sum(f['as_the_paper_counts'].values())} | |",
        kernel_limit=limit,
    )


def diagram_rows(r: dict) -> list[tuple[str, ...]]:
    """A row per Diagram: its wall time [ms], its time per step [us] and its real-time factor with the range."""
    rows = []
    for key, label in _DIAGRAMS.items():
        s = r["realtime"][key]
        low, high = s["realtime_factor_range"]
        rows.append(
            (
                label,
                f"{s['wall_s'] * 1e3:.1f}",
                f"{s['per_step_us']:.0f}",
                f"{s['realtime_factor']:.0f}x ({low:.0f}x-{high:.0f}x)",
            )
        )
    return rows


def target_rows(r: dict) -> list[tuple[str, ...]]:
    """Each measurement against its target of :data:`TARGETS`: ``(target, measured, met or not)``."""
    c, rt, b = r["cycle"], r["realtime"], r["batch"]
    drake, ours = c["drake_differential_ik"]["median_us"], c["ours"]["median_us"]
    logged, anchor = rt["ours_full_logging"], rt["drake_integrator"]
    realtime_target = TARGETS["realtime_multiple_of_drake_integrator"] * anchor["realtime_factor"]
    generic = c["generic_cycle"]["median_us"]
    rows = [
        (
            f"the cycle <= {TARGETS['cycle_fraction_of_drake']:g}x Drake's QP",
            f"{ours / drake:.3f}x",
            _verdict(ours <= TARGETS["cycle_fraction_of_drake"] * drake),
        ),
        (
            f"full logging >= {TARGETS['realtime_multiple_of_drake_integrator']:g}x Drake's integrator's real-time "
            "factor",
            f"{logged['realtime_factor'] / anchor['realtime_factor']:.3f}x",
            _verdict(logged["realtime_factor"] >= realtime_target),
        ),
        (
            f"the cycle of any arm, with its plant, <= {TARGETS['generic_cycle_fraction_of_drake']:g}x Drake's QP",
            f"{generic / drake:.3f}x",
            _verdict(generic <= TARGETS["generic_cycle_fraction_of_drake"] * drake),
        ),
        (
            f"batch >= {TARGETS['batch_cycles_per_s']:,.0f} control cycles/s",
            f"{b['cycles_per_s']:,.0f}",
            _verdict(b["cycles_per_s"] >= TARGETS["batch_cycles_per_s"]),
        ),
    ]
    if "batch_serial_chain" in r:
        bc = r["batch_serial_chain"]
        rows.append(
            (
                f"batch, any arm (a serial chain) >= {TARGETS['batch_serial_chain_cycles_per_s']:,.0f} control "
                "cycles/s",
                f"{bc['cycles_per_s']:,.0f}",
                _verdict(bc["cycles_per_s"] >= TARGETS["batch_serial_chain_cycles_per_s"]),
            )
        )
    if "start" in r:
        st, limit = r["start"], TARGETS["start_over_pydrake_import_s"]
        over = st["over_pydrake_import_s"]
        rows.append(
            (
                "`irb-drake run traj1-wdls --no-figure` in a new process, the first after an install as any later "
                f"one: <= {limit:g} s more than a bare `import pydrake.systems`",
                f"{st['run_s']:.2f} s against {st['pydrake_import_s']:.2f} s: {over:.2f} s more",
                _verdict(over <= limit),
            )
        )
    return rows


def bench_summary(r: dict) -> list[str]:
    """What ``irb-drake bench`` prints: each figure with its spread (the cycle's 99th percentile, the range of the
    real-time factors over the repeats) beside its anchor, and the load the machine had."""
    c = r["cycle"]
    ours, drake = c["ours"], c["drake_differential_ik"]
    lines = [
        f"cycle: ours {ours['median_us']:.1f} us median (p99 {ours['p99_us']:.1f}), Drake's QP "
        f"{drake['median_us']:.1f} us (p99 {drake['p99_us']:.1f}): {ours['median_us'] / drake['median_us']:.3f}x",
        f"batch: {r['batch']['cycles_per_s']:,.0f} cycles/s on {r['batch']['threads']} threads "
        f"({r['batch']['runs']:,} runs); any arm's serial chain {r['batch_serial_chain']['cycles_per_s']:,.0f}",
        "real time, median [lowest-highest] of the repeats:",
    ]
    for name, s in r["realtime"].items():
        low, high = s["realtime_factor_range"]
        lines.append(f"  {name}: {s['realtime_factor']:.0f}x [{low:.0f}-{high:.0f}] ({s['repeats']} repeats)")
    load = r["machine"].get("load_average")
    if load is not None:
        lines.append(f"load average at the start: {load[0]:.2f} (1 min) on {r['machine']['cores']} cores")
    return lines
