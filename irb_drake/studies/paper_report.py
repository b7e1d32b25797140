"""The side-by-side report of the paper's Section V and our simulation: :func:`build_report`.

The paper's numbers are in :mod:`~irb_drake.studies.paper_numbers`; everything in the "simulation" column is
measured here from the runs passed in, and each row's verdict is given by the rules of
:mod:`~irb_drake.studies.verdicts`; :mod:`~irb_drake.studies.results_page` renders the rows.
"""

from __future__ import annotations

import numpy as np

from irb_drake.analysis.desired_path import desired_path_configurations, singular_region
from irb_drake.control.weighting import weighted_jacobians
from irb_drake.model.kinematics import kinematics
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000, RobotTable
from irb_drake.motion.blended_line import cruise_speed_m_s
from irb_drake.sim.simulation import CaseResult
from irb_drake.studies.paper_numbers import PAPER, SHAPED
from irb_drake.studies.verdicts import Report, Row, ratio_verdict, row, time_verdict


def _joint_list(intervals) -> str:
    if not intervals:
        return "none"
    return "; ".join(f"joint {j} {a:.3f}-{b:.3f} s" for j, a, b in intervals)


def _mean(x: np.ndarray) -> float:
    return float(x.mean()) if x.size else float("nan")


def first_zero_crossing_s(t: np.ndarray, x: np.ndarray) -> float:
    """When ``x`` first changes sign, interpolated linearly between the two samples around it [s]."""
    k = np.flatnonzero(np.sign(x[1:]) != np.sign(x[:-1]))
    if not k.size:
        return float("nan")
    i = int(k[0])
    return float(t[i] + (t[i + 1] - t[i]) * x[i] / (x[i] - x[i + 1]))


def _u6_translation_in_region(logs, epsilon: float) -> float:
    """The mean norm of the translation part of u6, the output direction of the smallest singular value of the
    matrix the controller inverts (``W J``, or ``J`` unweighted), over the samples inside the singular region."""
    inside = singular_region(logs, epsilon)
    q = logs["q"][inside]
    if not len(q):
        return float("nan")
    J = kinematics(q).J
    if "wrist_weight" in logs:  # along the logged direction where the run logs it, else the wrist normal of eq. 23
        directions = logs["weighting_direction"][inside] if "weighting_direction" in logs else None
        J = weighted_jacobians(J, logs["wrist_weight"][inside], directions=directions)
    return float(np.linalg.norm(np.linalg.svd(J)[0][:, :3, 5], axis=1).mean())


def branch_gap(results: dict[str, CaseResult], joint: int = 3) -> float:
    """How far apart the two readings' DLS runs with feedback end in joint ``joint`` (0-based) [rad]."""
    unshaped, shaped = results["traj1-dls-fb"].logs["q"][-1], results[SHAPED["traj1-dls-fb"]].logs["q"][-1]
    return float(abs(unshaped[joint] - shaped[joint]))


def _peak(summary) -> tuple[float, int]:
    peaks = summary.peak_joint_speed_rad_s
    j = int(np.argmax(peaks))
    return peaks[j], j + 1


def _feedback_rows(
    results: dict[str, CaseResult], robot: RobotTable, desired_sigma6: dict[str, np.ndarray], dls: str, wdls: str
) -> list[Row]:
    """The rows of Trajectory 1 with feedback, from the runs ``dls`` and ``wdls`` (one reading of the feedback)."""
    d = results["traj1-dls"].summary
    f, fw = results[dls].summary, results[wdls].summary
    L_f, L_d = results[dls].logs, results["traj1-dls"].logs
    dq = f.joint_displacement_rad
    path = desired_path_configurations(results[dls].case, L_f["p_desired"], robot)
    path_dq = path[-1] - path[0]
    path_speed = np.abs(np.diff(path[:, [3, 5]], axis=0)).max() / float(L_f["t"][1])
    sat_46 = [iv for iv in f.saturation_intervals_s if iv[0] in (4, 6)]
    span = (min(iv[1] for iv in sat_46), max(iv[2] for iv in sat_46)) if sat_46 else None
    rows = [
        row(
            "T1 DLS + feedback",
            "saturation",
            PAPER["traj1-dls-fb"]["saturation"],
            _joint_list(f.saturation_intervals_s) + f"; peak {max(f.peak_joint_speed_rad_s):.2f} rad/s",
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
    peak_fw, joint_fw = _peak(fw)
    rows.append(
        row(
            "T1 WDLS + feedback",
            "joint speeds, error",
            "feasible, peaks below 5 rad/s; error converges to zero",
            f"peak {peak_fw:.2f} rad/s (joint {joint_fw}); final {fw.final_translation_error_m:.4f} m, "
            f"{fw.final_orientation_error_rad:.4f} rad",
            "Saturation: " + _joint_list(fw.saturation_intervals_s) + ".",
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


def build_report(
    results: dict[str, CaseResult], desired_sigma6: dict[str, np.ndarray], robot: RobotTable = IRB2000
) -> Report:
    """Compare every reported quantity; ``desired_sigma6`` is sigma6 on the desired path per case, ``robot``
    the kinematic table the runs used.  Trajectory 1 with feedback: the text's reading (K = 12 I) in the table,
    the shaped reading beside it."""
    rep = Report()
    S = {name: r.summary for name, r in results.items()}
    L = {name: r.logs for name, r in results.items()}
    rep.rows += _trajectory1_rows(results, S, L, robot)
    rep.rows += _feedback_rows(results, robot, desired_sigma6, "traj1-dls-fb", "traj1-wdls-fb")
    rep.shaped_rows = _feedback_rows(results, robot, desired_sigma6, SHAPED["traj1-dls-fb"], SHAPED["traj1-wdls-fb"])
    rep.rows += _trajectory2_rows(results, S, L, robot)
    rep.derived += _derived_rows(results, S, L, robot)
    return rep


def _trajectory1_rows(results: dict[str, CaseResult], S: dict, L: dict, robot: RobotTable) -> list[Row]:
    """The rows of Trajectory 1 without feedback (``S``, ``L``: each run's summary and logs by case)."""
    rows: list[Row] = []
    add = rows.append
    d, w = S["traj1-dls"], S["traj1-wdls"]
    peaks = {}
    for name, label in (("traj1-dls", "DLS"), ("traj1-wdls", "WDLS")):
        peak, joint = _peak(S[name])
        t_peak = float(L[name]["t"][int(np.argmax(np.abs(L[name]["qdot"][:-1, joint - 1])))])
        peaks[label] = (peak, joint, t_peak, ratio_verdict(peak, PAPER["traj1-dls"]["peak_speed"]))
    saturated = [name for name in ("traj1-dls", "traj1-wdls") if S[name].saturation_intervals_s]
    add(
        row(
            "T1 DLS and WDLS",
            "peak joint speed",
            'about 2 rad/s, feasible ("In both cases")',
            "; ".join(f"{label} {v[0]:.2f} rad/s (joint {v[1]}, at {v[2]:.3f} s)" for label, v in peaks.items())
            + (", no saturation" if not saturated else f", saturated: {', '.join(saturated)}"),
            "; ".join(f"{label} {v[3][1]}" for label, v in peaks.items())
            + ', with the ideal servo (other servos: "What the model leaves open").',
            *(("ratio", v[0], PAPER["traj1-dls"]["peak_speed"]) for v in peaks.values()),
            ("absent", bool(saturated)),
        )
    )
    why = {
        ("traj1-dls", "e_t"): "without feedback the error is what the damping gave up in the singular region, so it "
        f"depends on how close the path comes to the singularity (smallest sigma6 {d.min_sigma6_unweighted:.4f} "
        f"at {d.time_of_min_sigma6_s:.2f} s here).",
        ("traj1-dls", "e_o"): "the damped solution loses the angular component the wrist cannot produce there.",
        ("traj1-wdls", "e_t"): "weighting moves the inaccuracy to the infeasible angular direction; what is left "
        "is drift of the translation through the region.",
        ("traj1-wdls", "e_o"): "the down-weighted angular component is given up, as intended.",
    }
    for key, unit, label in (("e_t", "m", "translation"), ("e_o", "rad", "orientation")):
        field_name = "final_translation_error_m" if key == "e_t" else "final_orientation_error_rad"
        for case, s in (("traj1-dls", d), ("traj1-wdls", w)):
            _, phrase = ratio_verdict(getattr(s, field_name), PAPER[case][key])
            add(
                row(
                    "T1 " + ("DLS" if case == "traj1-dls" else "WDLS"),
                    f"final {label} error",
                    f"{PAPER[case][key]:g} {unit}",
                    f"{getattr(s, field_name):.4f} {unit}",
                    f"{phrase}; {why[case, key]}",
                    ("ratio", getattr(s, field_name), PAPER[case][key]),
                )
            )
    rows += _trajectory1_path_rows(results, S, L, robot)
    return rows


def _trajectory1_path_rows(results: dict[str, CaseResult], S: dict, L: dict, robot: RobotTable) -> list[Row]:
    """The rows of Trajectory 1 without feedback that concern its path: sigma6 and u6 in the singular region, the
    cruise speeds and the time of the wrist singularity."""
    rows: list[Row] = []
    add = rows.append
    d = S["traj1-dls"]
    eps = results["traj1-dls"].case.ik.epsilon
    inside_d = singular_region(L["traj1-dls"], eps)
    inside_w = singular_region(L["traj1-wdls"], eps)
    mean_d = _mean(L["traj1-dls"]["singular_values"][inside_d, 5])
    mean_w = _mean(L["traj1-wdls"]["singular_values"][inside_w, 5])
    add(
        row(
            "T1 WDLS",
            "sigma6 near the singularity",
            "much lower than with DLS",
            f"mean over the singular region {mean_w:.4f} (WDLS, of W J) vs {mean_d:.4f} (DLS)",
            f"Weighting removes most of the infeasible angular direction, so W J is {mean_d / mean_w:.1f}x "
            "closer to singular than J in the region.",
            ("lower", mean_d / mean_w),
        )
    )
    u6_d, u6_w = (_u6_translation_in_region(L[name], eps) for name in ("traj1-dls", "traj1-wdls"))
    add(
        row(
            "T1 WDLS",
            "translational components of u6",
            "small: the weighted solution is shaped so",
            f"mean norm of the translation part of u6 over the singular region {u6_w:.2f} (WDLS, of W J) vs "
            f"{u6_d:.2f} (DLS, of J)",
            f"u6 is the output direction the damping gives up; weighting turns it {u6_d / u6_w:.1f}x further "
            "toward the angular components.",
            ("lower", u6_d / u6_w),
        )
    )
    for name, label in (("traj1-dls", "T1"), ("traj2-a", "T2")):
        case = results[name].case
        cruise = float(cruise_speed_m_s(np.array(case.dp), case.duration, case.blend))
        add(
            row(
                label,
                "cruise speed |dp| / (T - t_b)",
                f"about {PAPER['cruise_m_s'][name]:g} m/s",
                f"{cruise:.3f} m/s",
                "The path of the case: its displacement, duration and blend as the paper gives them.",
                ("ratio", cruise, PAPER["cruise_m_s"][name]),
            )
        )
    t_sing = d.time_of_min_sigma6_s
    t_cross = first_zero_crossing_s(L["traj1-dls"]["t"], L["traj1-dls"]["q"][:, 4])
    q5_path = np.abs(desired_path_configurations(results["traj1-dls"].case, L["traj1-dls"]["p_desired"], robot)[:, 4])
    t_near = float(L["traj1-dls"]["t"][int(np.argmin(q5_path))])
    add(
        row(
            "T1",
            "time of the wrist singularity",
            "about 0.6 s",
            f"{t_cross:.3f} s, where the damped arm (DLS) crosses q5 = 0 (smallest sigma6 at {t_sing:.3f} s); "
            f"the desired path comes closest at {t_near:.3f} s",
            f"{abs(t_cross - PAPER['traj1-dls']['t_singularity']):.3f} s "
            + ("earlier" if t_cross < PAPER["traj1-dls"]["t_singularity"] else "later")
            + " than the paper's time. The reconstructed desired path never reaches the singularity: it comes "
            f"within {q5_path.min():.3f} rad of q5 = 0 at {t_near:.3f} s; the damped arm, "
            "which lags the path there, crosses q5 = 0 later.",
            ("time", t_cross, PAPER["traj1-dls"]["t_singularity"]),
        )
    )
    return rows


def _trajectory2_rows(results: dict[str, CaseResult], S: dict, L: dict, robot: RobotTable) -> list[Row]:
    """The rows of Trajectory 2 a), with two estimates, then b), with sigma6 only (:func:`_trajectory2b_rows`)."""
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
    peak_a, joint_a = _peak(a)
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
    rows += _trajectory2b_rows(results, S, L, robot)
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
        der(Row(name, "speed saturation", "", _joint_list(S[name].saturation_intervals_s), "", ""))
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
