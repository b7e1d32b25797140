"""``irb-drake soak``: a long teleoperation run that keeps crossing the wrist and shoulder singularities.

A :class:`SingularitySeekingCommand` plays a joystick operator who aims the
end effector at one singular configuration after another (wrist: q5 = 0;
shoulder: wrist centre on the joint 1 axis; both at once; or a random pose),
with a random wobble on the command, through the teleoperation Diagram of
:mod:`irb_drake.viz.teleop` (velocity-command source on a leash, DLS controller
with feedback, servo).  The checks: nothing non-finite, no speed or range
violation, the sigma6 estimate close to the full SVD wherever sigma5 and sigma6
are well apart, and the pose error bounded.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import Simulator

from irb_drake.analysis.summary import error_norms, peak_joint_speeds
from irb_drake.control.cycle import FALLBACK_DAMPING, RETRY_SPEED_RATIO
from irb_drake.control.faults import (
    MAX_ANGULAR_SPEED_RAD_S,
    MAX_LINEAR_SPEED_M_S,
    MAX_POSITION_M,
    RANGE_MARGIN_RAD,
)
from irb_drake.io.parameters import IKParameters
from irb_drake.io.report_template import render, table_rows
from irb_drake.model.kinematics import shoulder_singularity_function
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000
from irb_drake.systems.cartesian_velocity_source import MAX_LEAD_M, MAX_LEAD_RAD
from irb_drake.systems.singularity_seeking_command import SEGMENT_S, TARGET_KINDS, SingularitySeekingCommand
from irb_drake.viz.teleop import DEFAULT_Q0, build_teleop_diagram, teleop_logs


@dataclass
class SoakReport:
    cycles: int
    simulated_s: float
    wall_s: float
    figures: dict
    params: IKParameters


#: A cycle counts as near a singularity below this true sigma6.
NEAR_SINGULAR_SIGMA6 = 0.005
#: A visit to the wrist singularity: abs(q5) below this [rad]; to the shoulder's: the wrist centre this close
#: to the axis of joint 1 [m].
WRIST_VISIT_RAD = 0.01
SHOULDER_VISIT_M = 0.01


def soak_figures(logs: dict[str, np.ndarray]) -> dict:
    """The soak's checks and statistics from its logs."""
    q, qdot = logs["q"], logs["qdot"]
    e_t, e_o = error_norms(logs)
    sigma = logs["singular_values"]
    est = logs["sigma_estimates"][:, 1]
    finite = {name: bool(np.isfinite(value).all()) for name, value in logs.items()}
    speed_violations = int((np.abs(qdot) > IRB2000.speed_limits * (1 + 1e-12)).sum())
    range_violations = int(((q < IRB2000.lower_limits - 1e-12) | (q > IRB2000.upper_limits + 1e-12)).sum())
    ratio = sigma[:, 5] / sigma[:, 4]
    crossing = np.flatnonzero(logs["estimate_crossing"])
    near_crossing = np.zeros(len(est), dtype=bool)
    for k in crossing:
        near_crossing[max(0, k - 25) : k + 25] = True
    # one inverse-iteration step contracts the error by (sigma6/sigma5)^2: a quarter or less here
    separated = (ratio < 0.5) & ~near_crossing
    error = np.abs(est - sigma[:, 5])
    wrist = np.abs(q[:, 4]) < WRIST_VISIT_RAD
    shoulder = np.abs(shoulder_singularity_function(q)) < SHOULDER_VISIT_M

    def visits(flags):
        return int(np.sum(np.diff(flags.astype(int)) == 1) + flags[0])

    return {
        "all_finite": all(finite.values()),
        "non_finite_signals": [name for name, ok in finite.items() if not ok],
        "speed_violations": speed_violations,
        "range_violations": range_violations,
        "peak_speed_fraction_of_limit": float((peak_joint_speeds(qdot) / IRB2000.speed_limits).max()),
        "min_sigma6": float(sigma[:, 5].min()),
        "cycles_near_singular": int((sigma[:, 5] < NEAR_SINGULAR_SIGMA6).sum()),
        "wrist_singularity_visits": visits(wrist),
        "shoulder_singularity_visits": visits(shoulder),
        "both_at_once_cycles": int((wrist & shoulder).sum()),
        "sigma_crossings": len(crossing),
        "estimate_error_separated_max": float(error[separated].max()) if separated.any() else 0.0,
        "estimate_error_separated_p99": float(np.percentile(error[separated], 99)) if separated.any() else 0.0,
        "estimate_error_overall_max": float(error.max()),
        "separated_fraction": float(separated.mean()),
        "estimates_non_negative": bool((logs["sigma_estimates"] >= 0).all()),
        "max_translation_error_m": float(e_t.max()),
        "max_orientation_error_rad": float(e_o.max()),
        "leash_active_fraction": float(logs["leash_active"].mean()),
        "damping_fallbacks": int(logs["damping_fallback"].sum()),
        "faults": int((logs["fault"] != 0).sum()),
    }


def run_soak(cycles: int, *, seed: int = 0, params: IKParameters | None = None, progress=print) -> SoakReport:
    """Run the soak for ``cycles`` control periods and compute its figures."""
    params = params or IKParameters(scheme="wdls", feedback_gain=12.0)
    built = build_teleop_diagram(params, DEFAULT_Q0, command=SingularitySeekingCommand(seed), log=True)
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    start = time.perf_counter()
    chunk = max(1, cycles // 10)
    for k in range(chunk, cycles + chunk, chunk):
        simulator.AdvanceTo(min(k, cycles) * CONTROL_PERIOD_S + CONTROL_PERIOD_S / 2)
        progress(f"soak: {min(k, cycles):,} of {cycles:,} cycles, {time.perf_counter() - start:.0f} s")
    wall = time.perf_counter() - start
    logs = teleop_logs(built, simulator)
    return SoakReport(cycles, cycles * CONTROL_PERIOD_S, wall, soak_figures(logs), params)


#: The soak passes when its figures stay within these bounds.
BOUNDS = {
    # sigma6 estimate vs full SVD where sigma6 < sigma5 / 2, away from crossings: an eighth of epsilon
    "estimate_error_separated_max": 0.005,
    # the leash: 0.02 m and 0.05 rad ahead of the pose measured one period earlier, plus one period of
    # motion (about 1.5 m/s of tool speed; 5.24 rad/s, the fastest joint, times 12 ms)
    "max_translation_error_m": 0.04,
    "max_orientation_error_rad": 0.12,
}


def soak_passed(figures: dict) -> list[str]:
    """The failed checks (empty when the soak passed)."""
    failed = []
    if not figures["all_finite"]:
        failed.append(f"non-finite values in {figures['non_finite_signals']}")
    if figures["speed_violations"] or figures["range_violations"]:
        failed.append(f"{figures['speed_violations']} speed and {figures['range_violations']} range violations")
    if not figures["estimates_non_negative"]:
        failed.append("negative singular-value estimates")
    for name, bound in BOUNDS.items():
        if figures[name] > bound:
            failed.append(f"{name} = {figures[name]:.3g} > {bound:g}")
    return failed


def soak_figure_rows(report: SoakReport, seed: int) -> list[tuple[str, str]]:
    """The soak's figures as the rows of its table: ``(figure, value)``."""
    f = report.figures
    return [
        ("cycles (simulated time)", f"{report.cycles:,} ({report.simulated_s / 60:.1f} min), seed {seed}"),
        ("wall time", f"{report.wall_s:.0f} s"),
        ("non-finite values", "none" if f["all_finite"] else ", ".join(f["non_finite_signals"])),
        ("speed / range violations", f"{f['speed_violations']} / {f['range_violations']}"),
        ("largest joint speed / its limit", f"{f['peak_speed_fraction_of_limit']:.3f}"),
        ("smallest true sigma6", f"{f['min_sigma6']:.2e}"),
        (f"cycles with sigma6 < {NEAR_SINGULAR_SIGMA6:g}", f"{f['cycles_near_singular']:,}"),
        (f"visits to the wrist singularity (abs(q5) < {WRIST_VISIT_RAD:g} rad)", f"{f['wrist_singularity_visits']}"),
        (
            f"visits to the shoulder singularity (wrist centre within {SHOULDER_VISIT_M:g} m of the axis)",
            f"{f['shoulder_singularity_visits']}",
        ),
        ("cycles at both at once", f"{f['both_at_once_cycles']:,}"),
        ("sigma5/sigma6 crossings detected", f"{f['sigma_crossings']}"),
        (
            "sigma6 estimate error where sigma6 < sigma5 / 2, away from crossings (max / p99)",
            f"{f['estimate_error_separated_max']:.2e} / {f['estimate_error_separated_p99']:.2e} "
            f"({f['separated_fraction']:.0%} of cycles)",
        ),
        ("sigma6 estimate error, all cycles (max)", f"{f['estimate_error_overall_max']:.2e}"),
        ("estimates never negative", "yes" if f["estimates_non_negative"] else "NO"),
        ("largest pose error", f"{f['max_translation_error_m']:.4f} m, {f['max_orientation_error_rad']:.4f} rad"),
        ("cycles with the leash pulling the desired pose back", f"{f['leash_active_fraction']:.1%}"),
        ("damping fallbacks / input faults", f"{f['damping_fallbacks']} / {f['faults']}"),
    ]


def soak_markdown(report: SoakReport, seed: int) -> str:
    """``docs/robustness.md``: what is guarded against, how it is tested, and the soak's figures (the template
    ``irb_drake/io/templates/robustness.md``, with the guards' constants from the code)."""
    failed = soak_passed(report.figures)
    p = report.params
    return render(
        "robustness.md",
        fallback_damping=f"{FALLBACK_DAMPING:g}",
        retry_speed_ratio=f"{RETRY_SPEED_RATIO:g}",
        range_margin_rad=f"{RANGE_MARGIN_RAD:g}",
        max_position_m=f"{MAX_POSITION_M:g}",
        max_linear_speed_m_s=f"{MAX_LINEAR_SPEED_M_S:g}",
        max_angular_speed_rad_s=f"{MAX_ANGULAR_SPEED_RAD_S:g}",
        scheme=p.scheme.upper(),
        feedback_gain=f"{p.feedback_gain:g}",
        estimator=p.estimator,
        max_lead_m=f"{MAX_LEAD_M:g}",
        max_lead_rad=f"{MAX_LEAD_RAD:g}",
        target_kinds=", ".join(TARGET_KINDS),
        segment_shortest_s=f"{SEGMENT_S[0]:g}",
        segment_longest_s=f"{SEGMENT_S[1]:g}",
        result="**passed**." if not failed else "**failed**: " + "; ".join(failed) + ".",
        figure_rows=table_rows(soak_figure_rows(report, seed)),
        bounds=", ".join(f"{name} <= {bound:g}" for name, bound in BOUNDS.items()),
        cycles=report.cycles,
        seed=seed,
    )
