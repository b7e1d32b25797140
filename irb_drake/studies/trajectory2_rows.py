"""The paper report's rows of Trajectory 2, near the shoulder and through the wrist singularity: a) with the
estimates of sigma5 and sigma6 (the crossings detected) and b) with sigma6 only."""

from __future__ import annotations

import numpy as np

from irb_drake.model.robot import RobotTable
from irb_drake.sim.simulation import CaseResult
from irb_drake.studies.paper_numbers import PAPER
from irb_drake.studies.run_measures import peak_joint_speed
from irb_drake.studies.verdicts import Row, ratio_verdict, row, time_verdict


def trajectory2_rows(results: dict[str, CaseResult], S: dict, L: dict, robot: RobotTable) -> list[Row]:
    """The rows of Trajectory 2 a), with two estimates, then b), with sigma6 only."""
    return _trajectory2a_rows(results, S, L) + _trajectory2b_rows(results, S, L, robot)


def _trajectory2a_rows(results: dict[str, CaseResult], S: dict, L: dict) -> list[Row]:
    """The rows of Trajectory 2 a): the crossings, then the wrist singularity, the peak speed and the final errors."""
    rows: list[Row] = []
    add = rows.append
    a = S["traj2-a"]
    crossings = a.sigma_crossings_s
    paper_cross = PAPER["traj2-a"]["crossings"]
    both = len(crossings) == len(paper_cross)
    crossing_parts = [("present", both), *(("time", x, y) for x, y in zip(crossings, paper_cross, strict=False))]
    close = both and all(time_verdict(x, y) == "agrees" for x, y in zip(crossings, paper_cross, strict=True))
    period = float(L["traj2-a"]["t"][1])
    worst_periods = max((abs(x - y) / period for x, y in zip(crossings, paper_cross, strict=False)), default=0.0)
    add(
        row(
            "T2 a) two estimates",
            "crossings detected",
            "at about 0.15 s and 0.37 s",
            ", ".join(f"{x:.3f} s" for x in crossings) or "none",
            f"Both crossings are detected within {worst_periods:.1f} control periods of the paper's times."
            if close
            else "The crossings differ from the paper's.",
            *crossing_parts,
        )
    )
    return rows + _trajectory2a_motion_rows(results, S, L)


def _trajectory2a_motion_rows(results: dict[str, CaseResult], S: dict, L: dict) -> list[Row]:
    """Trajectory 2 a)'s wrist singularity, its peak joint speed and its final errors."""
    rows: list[Row] = []
    add = rows.append
    a = S["traj2-a"]
    k_a = int(np.argmin(np.abs(L["traj2-a"]["t"] - a.time_of_min_sigma6_s)))
    add(
        row(
            "T2 a) two estimates",
            "wrist singularity",
            "at about 0.22 s, well damped",
            f"smallest sigma6 {a.min_sigma6:.4f} at {a.time_of_min_sigma6_s:.3f} s, damping up to {a.max_damping:.3f}",
            f"There sigma6_hat = {float(L['traj2-a']['sigma_estimates'][k_a, 1]):.4f} against sigma6 = "
            f"{float(L['traj2-a']['singular_values'][k_a, 5]):.4f}, and lambda = "
            f"{float(L['traj2-a']['damping'][k_a]):.4f} of lambda_max = {results['traj2-a'].case.ik.lambda_max:g}.",
            ("time", a.time_of_min_sigma6_s, PAPER["traj2-a"]["t_wrist"]),
        )
    )
    peak_a, joint_a = peak_joint_speed(a)
    t_peak_a = float(L["traj2-a"]["t"][int(np.argmax(np.abs(L["traj2-a"]["qdot"][:-1, joint_a - 1])))])
    add(
        row(
            "T2 a) two estimates",
            "peak joint speed",
            "below 1.2 rad/s",
            f"{peak_a:.2f} rad/s (joint {joint_a})",
            f"The peak is at {t_peak_a:.3f} s.",
            ("bound", peak_a, PAPER["traj2-a"]["peak_below"]),
        )
    )
    for key, unit, label, field_name in (
        ("e_t", "m", "translation", "final_translation_error_m"),
        ("e_o", "rad", "orientation", "final_orientation_error_rad"),
    ):
        _, phrase = ratio_verdict(getattr(a, field_name), PAPER["traj2-a"][key])
        add(
            row(
                "T2 a) two estimates",
                f"final {label} error",
                f"{PAPER['traj2-a'][key]:g} {unit}",
                f"{getattr(a, field_name):.4f} {unit}",
                f"{phrase}; measured at {a.final_time_s:.3f} s, the first control sample after the 1.0 s move.",
                ("ratio", getattr(a, field_name), PAPER["traj2-a"][key]),
            )
        )
    return rows


def _trajectory2b_rows(results: dict[str, CaseResult], S: dict, L: dict, robot: RobotTable) -> list[Row]:
    """The rows of Trajectory 2 b), with the sigma6 estimate only, against case a)'s."""
    rows: list[Row] = []
    add = rows.append
    a, b = S["traj2-a"], S["traj2-b"]
    t_w = a.time_of_min_sigma6_s
    k = int(np.argmin(np.abs(L["traj2-b"]["t"] - t_w)))
    est_b = float(L["traj2-b"]["sigma_estimates"][k, 1])
    true_b = float(L["traj2-b"]["singular_values"][k, 5])
    add(
        row(
            "T2 b) sigma6 only",
            "wrist singularity",
            "missed: the estimate follows sigma5 after the crossing",
            f"at {t_w:.3f} s sigma6_hat = {est_b:.4f} while sigma6 = {true_b:.4f}; "
            + (
                f"crossings at {', '.join(f'{x:.3f} s' for x in b.sigma_crossings_s)}"
                if b.sigma_crossings_s
                else "no crossing detected"
            ),
            "The estimate tracks sigma5 after the crossing, as reported; what that does to the damping is the "
            "next row but one.",
            ("missed", est_b / true_b, bool(b.sigma_crossings_s)),
        )
    )
    qdot1_b, qdot1_a = L["traj2-b"]["qdot"][:-1, 0], L["traj2-a"]["qdot"][:-1, 0]
    k_peak = int(np.argmax(np.abs(qdot1_b)))
    q1_peak = float(qdot1_b[k_peak])
    limit = robot.speed_limits[0]
    saturated_1 = any(iv[0] == 1 for iv in b.saturation_intervals_s)
    reported = PAPER["traj2-b"]["joint1_saturation"]
    _, peak_phrase = ratio_verdict(q1_peak, reported)
    add(
        row(
            "T2 b) sigma6 only",
            "joint 1 peak speed",
            f"saturates at about {reported:g} rad/s",
            f"{q1_peak:.2f} rad/s at {float(L['traj2-b']['t'][k_peak]):.3f} s ({abs(q1_peak) / limit:.0%} of its "
            f"{limit:g} rad/s limit)" + (", saturated" if saturated_1 else ", not saturated"),
            f"{peak_phrase}; {abs(q1_peak) / np.abs(qdot1_a).max():.1f}x the peak of "
            f"case a), which is {float(qdot1_a[int(np.argmax(np.abs(qdot1_a)))]):.2f} rad/s."
            + ("" if saturated_1 else " Below the limit, so not the saturation the paper reports."),
            ("present", saturated_1),
            ("ratio", q1_peak, reported),
        )
    )
    return rows + _trajectory2b_damping_rows(results, S, L, k, est_b)


def _trajectory2b_damping_rows(results: dict[str, CaseResult], S: dict, L: dict, k: int, est_b: float) -> list[Row]:
    """Trajectory 2 b)'s damping at sample ``k``, the wrist singularity of a), where its estimate is ``est_b``,
    against a)'s; and its final errors against a)'s."""
    rows: list[Row] = []
    add = rows.append
    a, b = S["traj2-a"], S["traj2-b"]
    t_w = a.time_of_min_sigma6_s
    lambda_b, lambda_a = float(L["traj2-b"]["damping"][k]), float(L["traj2-a"]["damping"][k])
    lower = lambda_a / max(lambda_b, 1e-12)  # how many times lower b's damping is than a's, there
    add(
        row(
            "T2 b) sigma6 only",
            "damping around the wrist singularity",
            "a low damping factor (the missed singularity)",
            f"at {t_w:.3f} s: lambda = {lambda_b:.4f} in b), {lambda_a:.4f} in a) (lambda_max = "
            f"{results['traj2-b'].case.ik.lambda_max:g})",
            f"b)'s damping is {lower:.2f}x lower than a)'s there. The estimate b) follows, sigma5 = {est_b:.4f}, "
            "still lies inside "
            f"the singular region (epsilon = {results['traj2-b'].case.ik.epsilon:g}), so eq. 10 still damps; "
            f"joint 1 runs at {float(L['traj2-b']['qdot'][k, 0]):.2f} rad/s in b) against "
            f"{float(L['traj2-a']['qdot'][k, 0]):.2f} rad/s in a) there.",
            ("lower", lower),
        )
    )
    smaller = (
        b.final_translation_error_m < a.final_translation_error_m
        and b.final_orientation_error_rad < a.final_orientation_error_rad
    )
    add(
        row(
            "T2 b) sigma6 only",
            "final errors",
            "a little smaller than in a)",
            f"{b.final_translation_error_m:.4f} m, {b.final_orientation_error_rad:.4f} rad",
            f"Mean damping over the run: {float(L['traj2-b']['damping'].mean()):.4f} in b), "
            f"{float(L['traj2-a']['damping'].mean()):.4f} in a).",
            ("smaller", smaller),
        )
    )
    return rows
