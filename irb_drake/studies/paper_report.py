"""The side-by-side report of the paper's Section V and our simulation: :func:`build_report`.

The paper's numbers are in :mod:`~irb_drake.studies.paper_numbers`; everything in the "simulation" column is
measured from the runs passed in: here the feedback's rows and the derived ones, in
:mod:`~irb_drake.studies.trajectory1_rows` and :mod:`~irb_drake.studies.trajectory2_rows` the trajectories' own,
with the measures of :mod:`~irb_drake.studies.run_measures`.  Each row's verdict is given by the rules of
:mod:`~irb_drake.studies.verdicts`; :mod:`~irb_drake.studies.results_page` renders the rows.
"""

from __future__ import annotations

import numpy as np

from irb_drake.analysis.desired_path import desired_path_configurations
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000, RobotTable
from irb_drake.sim.simulation import CaseResult
from irb_drake.studies.paper_numbers import PAPER, SHAPED
from irb_drake.studies.run_measures import joint_intervals, peak_joint_speed
from irb_drake.studies.trajectory1_rows import trajectory1_rows
from irb_drake.studies.trajectory2_rows import trajectory2_rows
from irb_drake.studies.verdicts import Report, Row, ratio_verdict, row


def _feedback_rows(
    results: dict[str, CaseResult], robot: RobotTable, desired_sigma6: dict[str, np.ndarray], dls: str, wdls: str
) -> list[Row]:
    """The rows of Trajectory 1 with feedback, from the runs ``dls`` and ``wdls`` (one reading of the feedback)."""
    rows = _dls_feedback_rows(results, robot, dls)
    fw = results[wdls].summary
    L_f, L_d = results[dls].logs, results["traj1-dls"].logs
    peak_fw, joint_fw = peak_joint_speed(fw)
    rows.append(
        row(
            "T1 WDLS + feedback",
            "joint speeds, error",
            "feasible, peaks below 5 rad/s; error converges to zero",
            f"peak {peak_fw:.2f} rad/s (joint {joint_fw}); final {fw.final_translation_error_m:.4f} m, "
            f"{fw.final_orientation_error_rad:.4f} rad",
            "Saturation: " + joint_intervals(fw.saturation_intervals_s) + ".",
            ("absent", bool(fw.saturation_intervals_s)),
            ("bound", peak_fw, PAPER["traj1-wdls-fb"]["peak_below"]),
            ("converges", fw.target_reached),
        )
    )
    actual = {  # the estimate against sigma6 of the configuration the arm is in, at t_f
        name: abs(float(logs["sigma_estimates"][-1, 1] - logs["singular_values"][-1, 5]))
        for name, logs in ((dls, L_f), ("traj1-dls", L_d))
    }
    on_path = {  # and against sigma6 on the desired path there
        name: abs(float(logs["sigma_estimates"][-1, 1] - desired_sigma6[name][-1]))
        for name, logs in ((dls, L_f), ("traj1-dls", L_d))
    }
    rows.append(
        row(
            "T1 feedback",
            "sigma6 estimate outside the singular region",
            "tends to sigma6 with feedback, not without",
            f"at t_f, sigma6_hat minus sigma6 of the arm's configuration: {actual[dls]:.1e} with feedback, "
            f"{actual['traj1-dls']:.1e} without",
            "The estimate follows the actual sigma6 with and without feedback, so the paper's contrast is not "
            f"reproduced; it holds only against sigma6 of the desired path ({on_path[dls]:.4f} with feedback, "
            f"{on_path['traj1-dls']:.4f} without), which the arm reaches only when feedback removes the error.",
            ("contrast", actual["traj1-dls"] / max(actual[dls], 1e-300)),
        )
    )
    return rows


def _dls_feedback_rows(results: dict[str, CaseResult], robot: RobotTable, dls: str) -> list[Row]:
    """The rows of DLS with feedback, the run ``dls``: its saturation, its error after the singular region and the
    turn of joints 4 and 6."""
    d, f = results["traj1-dls"].summary, results[dls].summary
    L_f = results[dls].logs
    dq = f.joint_displacement_rad
    path = desired_path_configurations(results[dls].case, L_f["p_desired"], robot)
    path_dq = path[-1] - path[0]
    path_speed = np.abs(np.diff(path[:, [3, 5]], axis=0)).max() / float(L_f["t"][1])
    sat_46 = [iv for iv in f.saturation_intervals_s if iv[0] in (4, 6)]
    span = (min(iv[1] for iv in sat_46), max(iv[2] for iv in sat_46)) if sat_46 else None
    return [
        row(
            "T1 DLS + feedback",
            "saturation",
            PAPER["traj1-dls-fb"]["saturation"],
            joint_intervals(f.saturation_intervals_s) + f"; peak {max(f.peak_joint_speed_rad_s):.2f} rad/s",
            ("Joints 4 and 6 saturate" if sat_46 else "Joints 4 and 6 do not saturate")
            + (f", from {span[0]:.3f} to {span[1]:.3f} s against the paper's 0.6-0.8 s." if span else "."),
            ("present", bool(sat_46)),
            *((("interval", span, PAPER["traj1-dls-fb"]["saturation_s"]),) if span else ()),
        ),
        row(
            "T1 DLS + feedback",
            "error after the singular region",
            "converges to zero",
            f"{f.final_translation_error_m:.4f} m, {f.final_orientation_error_rad:.4f} rad at the end",
            f"The correction removes {1 - f.final_translation_error_m / d.final_translation_error_m:.0%} of "
            "the translation error left without feedback.",
            ("converges", f.target_reached),
        ),
        row(
            "T1 DLS + feedback",
            "reorientation of joints 4 and 6",
            "about +-pi",
            f"{dq[3]:+.2f} rad and {dq[5]:+.2f} rad",
            f"The exact solution on the desired path turns joints 4 and 6 by {path_dq[3]:+.2f} and "
            f"{path_dq[5]:+.2f} rad (at up to {path_speed:.1f} rad/s); q5 ends at {L_f['q'][-1, 4]:+.2f} rad, and "
            "(q4 + pi, -q5, q6 + pi) is the same end-effector pose, the other wrist branch: runs that end on "
            "branches pi apart differ by pi in joints 4 and 6.",
            ("ratio", abs(dq[3]), PAPER["traj1-dls-fb"]["reorientation"]),
            ("ratio", abs(dq[5]), PAPER["traj1-dls-fb"]["reorientation"]),
        ),
    ]


def build_report(
    results: dict[str, CaseResult], desired_sigma6: dict[str, np.ndarray], robot: RobotTable = IRB2000
) -> Report:
    """Compare every reported quantity; ``desired_sigma6`` is sigma6 on the desired path per case, ``robot``
    the kinematic table the runs used.  Trajectory 1 with feedback: the text's reading (K = 12 I) in the table,
    the shaped reading beside it."""
    rep = Report()
    S = {name: r.summary for name, r in results.items()}
    L = {name: r.logs for name, r in results.items()}
    rep.rows += trajectory1_rows(results, S, L, robot)
    rep.rows += _feedback_rows(results, robot, desired_sigma6, "traj1-dls-fb", "traj1-wdls-fb")
    rep.shaped_rows = _feedback_rows(results, robot, desired_sigma6, SHAPED["traj1-dls-fb"], SHAPED["traj1-wdls-fb"])
    rep.rows += trajectory2_rows(results, S, L, robot)
    rep.derived += _derived_rows(results, S, L, robot)
    return rep


def _derived_rows(results: dict[str, CaseResult], S: dict, L: dict, robot: RobotTable) -> list[Row]:
    """The comparisons derived from the rows: ratios, saturation intervals, displacements, crossings, flops."""
    rows: list[Row] = []
    der = rows.append
    d, w = S["traj1-dls"], S["traj1-wdls"]
    crossings = S["traj2-a"].sigma_crossings_s
    f, fs = S["traj1-dls-fb"], S[SHAPED["traj1-dls-fb"]]
    dq, dq_s = f.joint_displacement_rad, fs.joint_displacement_rad
    path = desired_path_configurations(results["traj1-dls-fb"].case, L["traj1-dls-fb"]["p_desired"], robot)
    path_dq = path[-1] - path[0]
    ratio_t = d.final_translation_error_m / w.final_translation_error_m
    ratio_o = w.final_orientation_error_rad / d.final_orientation_error_rad
    der(
        Row(
            "T1",
            "translation error ratio DLS / WDLS",
            "about 20 (0.055 / 0.0025 = 22)",
            f"{ratio_t:.1f}",
            ratio_verdict(ratio_t, PAPER["traj1-dls"]["e_t"] / PAPER["traj1-wdls"]["e_t"])[0],
            "",
        )
    )
    der(
        Row(
            "T1",
            "orientation error ratio WDLS / DLS",
            "about 2 (0.12 / 0.06)",
            f"{ratio_o:.2f}",
            ratio_verdict(ratio_o, PAPER["traj1-wdls"]["e_o"] / PAPER["traj1-dls"]["e_o"])[0],
            "",
        )
    )
    for name in ("traj1-dls", "traj1-wdls", "traj1-dls-fb", "traj1-wdls-fb", "traj2-a", "traj2-b", *SHAPED.values()):
        der(Row(name, "speed saturation", "", joint_intervals(S[name].saturation_intervals_s), "", ""))
    der(
        Row(
            "T1 DLS + feedback",
            "joints 4 and 6 displacement",
            "about +-pi",
            f"{dq[3]:+.2f}, {dq[5]:+.2f} rad; with the shaping of eq. 27 {dq_s[3]:+.2f}, {dq_s[5]:+.2f} rad; "
            f"exact IK on the desired path {path_dq[3]:+.2f}, {path_dq[5]:+.2f} rad",
            "",
            "",
        )
    )
    der(Row("T2", "crossing times", "0.15 s, 0.37 s", ", ".join(f"{x:.3f} s" for x in crossings) or "none", "", ""))
    flops = PAPER["flops"]
    total = sum(flops.values())
    der(
        Row(
            "T",
            "the cycle's flops (Section IV) and the throughput they need",
            " + ".join(str(x) for x in flops.values()) + f" = {total} flops every {CONTROL_PERIOD_S * 1e3:g} ms, on "
            "a 25 MHz Motorola 68040",
            f"{total / CONTROL_PERIOD_S / 1e6:.3f} Mflop/s fit the period (the paper states no throughput of its "
            "processor; our own count of the cycle is in docs/benchmarks.md)",
            "",
            "",
        )
    )
    return rows
