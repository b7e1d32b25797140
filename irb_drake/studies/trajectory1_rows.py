"""The paper report's rows of Trajectory 1, through the wrist singularity: DLS and WDLS's peak joint speeds, and
along the path sigma6, its estimate and the translational part of u6."""

from __future__ import annotations

import numpy as np

from irb_drake.analysis.desired_path import desired_path_configurations, singular_region
from irb_drake.model.robot import RobotTable
from irb_drake.motion.blended_line import cruise_speed_m_s
from irb_drake.sim.simulation import CaseResult
from irb_drake.studies.paper_numbers import PAPER
from irb_drake.studies.run_measures import (
    first_zero_crossing_s,
    mean_or_nan,
    peak_joint_speed,
    u6_translation_in_region,
)
from irb_drake.studies.verdicts import Row, ratio_verdict, row


def trajectory1_rows(results: dict[str, CaseResult], S: dict, L: dict, robot: RobotTable) -> list[Row]:
    """The rows of Trajectory 1 without feedback (``S``, ``L``: each run's summary and logs by case)."""
    rows: list[Row] = []
    add = rows.append
    d, w = S["traj1-dls"], S["traj1-wdls"]
    peaks = {}
    for name, label in (("traj1-dls", "DLS"), ("traj1-wdls", "WDLS")):
        peak, joint = peak_joint_speed(S[name])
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
    eps = results["traj1-dls"].case.ik.epsilon
    inside_d = singular_region(L["traj1-dls"], eps)
    inside_w = singular_region(L["traj1-wdls"], eps)
    mean_d = mean_or_nan(L["traj1-dls"]["singular_values"][inside_d, 5])
    mean_w = mean_or_nan(L["traj1-wdls"]["singular_values"][inside_w, 5])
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
    u6_d, u6_w = (u6_translation_in_region(L[name], eps) for name in ("traj1-dls", "traj1-wdls"))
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
    return rows + _cruise_and_singularity_rows(results, S, L, robot)


def _cruise_and_singularity_rows(results: dict[str, CaseResult], S: dict, L: dict, robot: RobotTable) -> list[Row]:
    """The cruise speeds of Trajectories 1 and 2, and when Trajectory 1 meets the wrist singularity."""
    rows: list[Row] = []
    add = rows.append
    d = S["traj1-dls"]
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
