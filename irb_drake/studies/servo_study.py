"""The servo study of ``docs/results.md``: the paper's cases again, with lagging and delayed servos.

Every case of the reproduction runs with each servo of :data:`SERVO_GRID` on
the batch engine (bitwise the Diagram, tested), and the same report is built
from the runs, so each servo gets its own verdicts.  The table follows the
behaviours a servo may change: the saturation and the turn of joints 4 and 6
in Trajectory 1 with feedback (K = 12 I, as the text has it), when the arm
crosses the wrist singularity in Trajectory 1, and joint 1 and the damping
around the wrist singularity in Trajectory 2 b.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from irb_drake.analysis.summary import summarize
from irb_drake.io.cases import Case, step_count
from irb_drake.io.servo_spec import IDEAL_SERVO, ServoSpec
from irb_drake.loop.batch import simulate_batch
from irb_drake.model.kinematics import IRB2000_KINEMATICS, ClosedFormKinematics
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000
from irb_drake.sim.simulation import CaseResult
from irb_drake.studies.paper_report import build_report
from irb_drake.studies.run_measures import first_zero_crossing_s
from irb_drake.studies.verdicts import Report

#: Lags of 0.5 to 8 control periods and delays of 1 to 8 periods: the plausible range of a 1990s joint servo.
SERVO_GRID = (
    IDEAL_SERVO,
    *(ServoSpec("first_order", time_constant_s=round(k * CONTROL_PERIOD_S, 6)) for k in (0.5, 1, 2, 4, 8)),
    *(ServoSpec("delay", delay_periods=d) for d in (1, 2, 4, 8)),
)
FIGURE = "figures/servo_study_traj1_fb_wrist.png"


@dataclass
class ServoRun:
    servo: ServoSpec
    results: dict[str, CaseResult]
    report: Report


def run_with_servo(
    cases: list[Case],
    servo: ServoSpec,
    period_s: float = CONTROL_PERIOD_S,
    model: ClosedFormKinematics = IRB2000_KINEMATICS,
) -> dict[str, CaseResult]:
    """The cases with ``servo`` (and ``model``'s table), on the batch engine (one batch per duration), as the
    Diagram would log them."""
    groups: dict[int, list[Case]] = defaultdict(list)
    for case in cases:
        groups[step_count(case.duration, period_s)].append(case.replace(servo=servo))
    results = {}
    for group in groups.values():
        batch = simulate_batch(group, period_s=period_s, model=model)
        for i, case in enumerate(group):
            logs = batch.run_logs(i)
            results[case.name] = CaseResult(case, logs, summarize(case, logs, period_s=period_s, model=model), 0.0)
    return {case.name: results[case.name] for case in cases}


def servo_study(cases: list[Case], desired_sigma6: dict[str, np.ndarray]) -> list[ServoRun]:
    """Every servo of :data:`SERVO_GRID` on ``cases`` (the reproduction's), with its report."""
    runs = []
    for servo in SERVO_GRID:
        results = run_with_servo(cases, servo)
        runs.append(ServoRun(servo, results, build_report(results, desired_sigma6)))
    return runs


def _saturation_46(result: CaseResult) -> str:
    spans = [iv for iv in result.summary.saturation_intervals_s if iv[0] in (4, 6)]
    return "; ".join(f"{j}: {a:.2f}-{b:.2f} s" for j, a, b in spans) or "none"


def servo_study_lines(runs: list[ServoRun]) -> list[str]:
    """The table of the section "What the model leaves open"."""
    lines = [
        "| servo | T1 DLS + fb: joints 4, 6 saturated | turn of joints 4, 6 [rad] | T1 DLS: crosses q5 = 0 at [s] "
        "| T2 b: joint 1 peak [rad/s] (at [s]) | T2 b: damping at the wrist singularity (a: two estimates) "
        "| agree / same magnitude / differ |",
        "|---|---|---|---|---|---|---|",
    ]
    for run in runs:
        fb, dls, b = run.results["traj1-dls-fb"], run.results["traj1-dls"], run.results["traj2-b"]
        turn = fb.summary.joint_displacement_rad
        qdot1 = b.logs["qdot"][:-1, 0]
        k_peak = int(np.argmax(np.abs(qdot1)))
        t_wrist = run.results["traj2-a"].summary.time_of_min_sigma6_s
        k_wrist = int(np.argmin(np.abs(b.logs["t"] - t_wrist)))
        lambda_a = float(run.results["traj2-a"].logs["damping"][k_wrist])
        crossing = first_zero_crossing_s(dls.logs["t"], dls.logs["q"][:, 4])
        lines.append(
            f"| {run.servo.label} | {_saturation_46(fb)} | {turn[3]:+.2f}, {turn[5]:+.2f} "
            f"| {crossing:.3f} | {qdot1[k_peak]:.2f} ({float(b.logs['t'][k_peak]):.3f}) "
            f"| {float(b.logs['damping'][k_wrist]):.4f} ({lambda_a:.4f}) | {run.report.tally_text()} |"
        )
    return lines


def plot_servo_study(runs: list[ServoRun], path: Path) -> None:
    """Joints 4 and 6 of Trajectory 1, DLS with feedback, for every servo; the speed limits dash-dotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    colours = plt.get_cmap("tab10")
    for i, run in enumerate(runs):
        logs = run.results["traj1-dls-fb"].logs
        for ax, joint in zip(axes, (3, 5), strict=True):
            ax.plot(logs["t"][:-1], logs["qdot"][:-1, joint], color=colours(i % 10), lw=1.0, label=run.servo.label)
    for ax, joint in zip(axes, (3, 5), strict=True):
        for sign in (-1, 1):
            ax.axhline(sign * IRB2000.speed_limits[joint], color="tab:red", lw=0.8, ls="-.")
        ax.set_ylabel(f"joint {joint + 1} velocity [rad/s]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    axes[1].set_xlabel("time [s]")
    fig.suptitle("Trajectory 1, DLS with feedback, with each servo model", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
