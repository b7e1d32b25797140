"""``irb-drake compare``: every singularity-handling scheme on Trajectories 1 and 2, side by side.

Each scheme's controller runs in the same Diagram (trajectory source, servo,
loggers; see :mod:`irb_drake.schemes.catalog`) without feedback correction,
as in the paper's base cases.  Errors are measured from the logged joint
angles by the closed-form kinematics, the same way for every scheme.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from irb_drake.analysis.summary import (
    applied_joint_velocities,
    peak_joint_speeds,
    time_flagged_s,
    tracking_error_norms,
)
from irb_drake.io.cases import BUILTIN_CASES, Case, step_count
from irb_drake.model.kinematics import kinematics
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000
from irb_drake.motion.blended_line import desired_motion
from irb_drake.schemes.catalog import SCHEMES, CatalogEntry
from irb_drake.sim.builders import DESIRED_MOTION_PORTS, add_case_trajectory_and_loop, add_loggers, collect_logs
from irb_drake.viz.palette import line_style

#: The compared trajectories: the paper's two, the DLS parameters of its cases, no feedback.
TRAJECTORIES: dict[str, Case] = {"Trajectory 1": BUILTIN_CASES["traj1-dls"], "Trajectory 2": BUILTIN_CASES["traj2-a"]}

_LOGS = {
    "q": ("servo", "joint_positions"),
    "qdot": ("servo", "joint_velocities"),
    "speed_saturated": ("servo", "speed_saturated"),
    "range_clamped": ("servo", "range_clamped"),
    "p_desired": ("source", "desired_position"),
}


@dataclass
class SchemeRun:
    scheme: CatalogEntry
    case: Case
    logs: dict[str, np.ndarray] | None
    metrics: dict | None
    skipped: str | None = None  # why the scheme could not run here


def tracking_errors(case: Case, logs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Translation and orientation error norms per sample [m], [rad], from the logged joint angles."""
    return tracking_error_norms(np.array(case.q0), logs["q"], logs["p_desired"])


def scheme_metrics(case: Case, logs: dict[str, np.ndarray], compute_times_s, period_s: float) -> dict:
    """Final errors, peak speed, time saturated, acceleration spike and compute time of one run."""
    e_t, e_o = tracking_errors(case, logs)
    qdot = applied_joint_velocities(logs)
    peaks = peak_joint_speeds(qdot)
    joint = int(np.argmax(peaks / IRB2000.speed_limits))
    accel = np.abs(np.diff(np.vstack([np.zeros(6), qdot]), axis=0)).max() / period_s
    saturated = logs["speed_saturated"][:-1]
    times = np.asarray(compute_times_s, dtype=float) * 1e6
    return {
        "final_translation_error_m": float(e_t[-1]),
        "final_orientation_error_rad": float(e_o[-1]),
        "max_translation_error_m": float(e_t.max()),
        "peak_joint_speed_rad_s": [float(x) for x in peaks],
        "peak_speed_joint": joint + 1,
        "peak_speed_fraction_of_limit": float(peaks[joint] / IRB2000.speed_limits[joint]),
        "time_saturated_s": float(time_flagged_s(saturated, period_s)),
        "joint_seconds_saturated": float(saturated.sum() * period_s),
        "time_at_range_limit_s": float(time_flagged_s(logs["range_clamped"][:-1], period_s)),
        "max_joint_acceleration_rad_s2": float(accel),
        "compute_time_median_us": float(np.median(times)),
        "compute_time_p99_us": float(np.percentile(times, 99)),
    }


def simulate_scheme(case: Case, scheme: CatalogEntry, *, period_s: float = CONTROL_PERIOD_S) -> dict[str, np.ndarray]:
    """The logs of ``case`` run with ``scheme``'s controller in the Diagram; ImportError if its library is missing."""
    controller = scheme.make(case.ik)
    builder = DiagramBuilder()
    source, loop = add_case_trajectory_and_loop(builder, case, controller, period_s=period_s)
    systems = {"source": source, "servo": loop.servo}
    loggers = add_loggers(builder, systems, _LOGS, period_s)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    steps = step_count(case.duration, period_s)
    simulator.AdvanceTo((steps + 0.5) * period_s)
    return collect_logs(loggers, simulator.get_context())


def run_scheme(case: Case, scheme: CatalogEntry, *, period_s: float = CONTROL_PERIOD_S) -> SchemeRun:
    """Simulate ``case`` with ``scheme``'s controller; a scheme whose library is missing is skipped."""
    try:
        logs = simulate_scheme(case, scheme, period_s=period_s)
    except ImportError as err:
        return SchemeRun(scheme, case, None, None, skipped=str(err))
    metrics = scheme_metrics(case, logs, controller_times_s(scheme.make(case.ik), case, logs), period_s)
    return SchemeRun(scheme, case, logs, metrics)


def controller_times_s(controller, case: Case, logs: dict[str, np.ndarray]) -> np.ndarray:
    """Wall time of one evaluation of ``controller``'s ``joint_increments`` at each logged sample [s].

    A fresh copy of the controller, alone in its context, is given the run's logged measured angles
    and desired motion one sample at a time (each new input invalidates its cache), so the time is
    the controller's cost per cycle as a Diagram calls it, measured here rather than inside it.
    """
    context = controller.CreateDefaultContext()
    ports = {name: controller.GetInputPort(name) for name in (*DESIRED_MOTION_PORTS, "joint_positions")}
    start = kinematics(np.array(case.q0))
    R_d = start.R.reshape(9)
    v_d = desired_motion(logs["t"], start.p_m, case.dp, case.duration, case.blend)[1]
    ports["desired_orientation"].FixValue(context, R_d)
    ports["joint_positions"].FixValue(context, logs["q"][0])
    ports["desired_position"].FixValue(context, logs["p_desired"][0])
    ports["desired_velocity"].FixValue(context, v_d[0])
    Simulator(controller, context).Initialize()  # the initialization events (the estimate's full SVD)
    increments = controller.GetOutputPort("joint_increments")
    times = np.empty(len(logs["t"]))
    for k in range(len(logs["t"])):
        ports["joint_positions"].FixValue(context, logs["q"][k])
        ports["desired_position"].FixValue(context, logs["p_desired"][k])
        ports["desired_velocity"].FixValue(context, v_d[k])
        start = time.perf_counter()
        increments.Eval(context)
        times[k] = time.perf_counter() - start
    return times


def run_comparison(
    trajectories: dict[str, Case] = TRAJECTORIES,
    schemes: Iterable[CatalogEntry] = SCHEMES.values(),
    progress: Callable[[str], None] = print,
) -> dict[str, list[SchemeRun]]:
    """Every scheme on every trajectory, one progress line per run."""
    schemes = list(schemes)
    out = {}
    for title, case in trajectories.items():
        out[title] = []
        for scheme in schemes:
            start = time.perf_counter()
            run = run_scheme(case, scheme)
            out[title].append(run)
            status = f"skipped ({run.skipped})" if run.skipped else f"{time.perf_counter() - start:.2f} s"
            progress(f"{title}: {scheme.name}: {status}")
    return out


def plot_comparison(title: str, runs: list[SchemeRun], path: Path) -> Path:
    """Translation and orientation error and the largest joint speed (fraction of its limit) per scheme: our
    controller's schemes in the left column, the other methods in the right, each column with its legend below
    it (off the data), each scheme a colour and dash pattern of its own."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ran = [r for r in runs if r.logs is not None]
    groups = (
        ("the paper's controller and its variants", [r for r in ran if r.scheme.batchable]),
        ("other methods", [r for r in ran if not r.scheme.batchable]),
    )
    fig, axes = plt.subplots(3, 2, figsize=(13, 11), sharex=True, sharey="row")
    for column, (heading, members) in enumerate(groups):
        for i, run in enumerate(members):
            t = run.logs["t"]
            e_t, e_o = tracking_errors(run.case, run.logs)
            style = line_style(i)
            axes[0, column].plot(t, np.maximum(e_t, 1e-5), label=run.scheme.label, **style)
            axes[1, column].plot(t, np.maximum(e_o, 1e-5), **style)
            fraction = (np.abs(run.logs["qdot"][:-1]) / IRB2000.speed_limits).max(axis=1)
            axes[2, column].step(t[:-1], fraction, where="post", **style)
        axes[0, column].set_title(heading, fontsize=10)
        axes[2, column].axhline(1.0, color="0.3", lw=0.8, ls=":")
        axes[2, column].set_xlabel("time [s]")
        handles, labels = axes[0, column].get_legend_handles_labels()
        if handles:
            axes[2, column].legend(handles, labels, fontsize=8, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.18))
    axes[0, 0].set_ylabel("translation error norm [m]")
    axes[1, 0].set_ylabel("orientation error norm [rad]")
    axes[2, 0].set_ylabel("largest joint speed / its limit")
    for ax in axes[:2].ravel():
        ax.set_yscale("log")
        ax.set_ylim(1e-4, None)
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    fig.suptitle(f"{title}: singularity-handling schemes (no feedback)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def _row(run: SchemeRun) -> str:
    if run.skipped:
        return f"| {run.scheme.label} | skipped: {run.skipped} |||||||"
    m = run.metrics
    return (
        f"| {run.scheme.label} | {m['final_translation_error_m']:.4f} | {m['final_orientation_error_rad']:.4f} "
        f"| {m['peak_joint_speed_rad_s'][m['peak_speed_joint'] - 1]:.2f} (joint {m['peak_speed_joint']}, "
        f"{m['peak_speed_fraction_of_limit']:.0%}) | {m['time_saturated_s']:.3f} | {m['time_at_range_limit_s']:.3f} "
        f"| {m['max_joint_acceleration_rad_s2']:.0f} | {m['compute_time_median_us']:.0f} |"
    )


def comparison_markdown(results: dict[str, list[SchemeRun]], machine: str, figure_dir: str = "figures") -> str:
    """``docs/comparison.md``: one table and one figure per trajectory."""
    first_runs = next(iter(results.values()))
    ik = first_runs[0].case.ik
    gains = sorted({r.case.ik.feedback_gain for runs in results.values() for r in runs})
    lines = [
        "# Singularity-handling schemes compared",
        "",
        "Generated by `irb-drake compare`. Every scheme runs as the controller of the same Drake diagram "
        "(Cartesian trajectory source, joint-increment servo with speed and range saturation, "
        f"T = {CONTROL_PERIOD_S * 1e3:g} ms), with feedback gain {', '.join(f'{g:g}' for g in gains)} 1/s, "
        f"on the paper's two trajectories with its parameters (epsilon = {ik.epsilon:g}, "
        f"lambda_max = {ik.lambda_max:g}, w_min = {ik.w_min:g}). Errors are computed from the logged joint "
        "angles. Compute time is the wall time of one evaluation of the controller system's "
        "`joint_increments` output at each logged sample (the whole cycle, called from Drake as in the "
        f"Diagram), on {machine}; see docs/benchmarks.md for the controller's cost in detail.",
        "",
        "| scheme | what it does |",
        "|---|---|",
    ]
    first = next(iter(results.values()))
    lines += [f"| {r.scheme.label} | {r.scheme.description} |" for r in first]
    for title, runs in results.items():
        case = runs[0].case
        lines += [
            "",
            f"## {title}",
            "",
            f"Start q0 = ({', '.join(f'{x:.4g}' for x in case.q0)}) rad, dp = {tuple(case.dp)} m over "
            f"{case.duration:g} s (blend {case.blend:g} s).",
            "",
            "| scheme | final translation error [m] | final orientation error [rad] | peak joint speed [rad/s] "
            "| time saturated [s] | time at a joint limit [s] | largest joint acceleration [rad/s^2] "
            "| compute per cycle, median [us] |",
            "|---|---|---|---|---|---|---|---|",
            *[_row(r) for r in runs],
            "",
            f"![{title}]({figure_dir}/comparison_{title.lower().replace(' ', '')}.png)",
        ]
        ran = [r for r in runs if r.metrics]
        feasible = [r for r in ran if r.metrics["time_saturated_s"] == 0.0]
        if feasible:
            best = min(feasible, key=lambda r: r.metrics["final_translation_error_m"])
            lines += [
                "",
                f"Among the schemes that never saturate, the smallest final translation error is that of "
                f"{best.scheme.label} ({best.metrics['final_translation_error_m']:.4f} m). Saturating schemes: "
                + (", ".join(r.scheme.label for r in ran if r.metrics["time_saturated_s"] > 0) or "none")
                + ".",
            ]
    lines.append("")
    return "\n".join(lines)
