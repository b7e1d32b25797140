"""The side-by-side report of the paper's Section V and our simulation.

:data:`PAPER` holds the paper's reported numbers (``docs/method.md``,
table "Reported results"); everything in the "simulation" column is measured
from the runs passed in, and each row's sentence is chosen by comparing the two.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from irb_drake.analysis.desired_path import desired_path_configurations, singular_region
from irb_drake.analysis.summary import REACHED_TOLERANCE_M, REACHED_TOLERANCE_RAD
from irb_drake.control.weighting import weighted_jacobians
from irb_drake.io.cases import Case
from irb_drake.model.kinematics import kinematics
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000, RobotTable
from irb_drake.motion.blended_line import cruise_speed_m_s
from irb_drake.sim.simulation import CaseResult

#: The paper's reported values (real robot), quoted from the paper.
PAPER = {
    "traj1-dls": {"peak_speed": 2.0, "e_t": 0.055, "e_o": 0.06, "t_singularity": 0.6},
    "traj1-wdls": {"e_t": 0.0025, "e_o": 0.12},
    "traj1-dls-fb": {
        "saturation": "joints 4 and 6 at +5 and -5 rad/s, 0.6-0.8 s",
        "saturation_s": (0.6, 0.8),
        "reorientation": np.pi,
    },
    "traj1-wdls-fb": {"peak_below": 5.0},
    "traj2-a": {"crossings": (0.15, 0.37), "t_wrist": 0.22, "peak_below": 1.2, "e_t": 0.03, "e_o": 0.015},
    "cruise_m_s": {"traj1-dls": 0.5, "traj2-a": 0.166},
    # Section IV's flop counts of one cycle: kinematics and Jacobian, the solve of eq. 4, the sigma6 and sigma5
    # estimates; Section V: run on a 25 MHz Motorola 68040 every 12 ms
    "flops": {"kinematics": 127, "solve": 466, "sigma6": 92, "sigma5": 115},
    "traj2-b": {"joint1_saturation": -2.0},
}


def expected_outcome(case: Case) -> str | None:
    """What the paper reports for a built-in case left short of its final pose, in words; None for others."""
    from irb_drake.io.cases import BUILTIN_CASES

    if BUILTIN_CASES.get(case.name) != case:
        return None
    reported = PAPER.get(case.name, {})
    if case.name == "traj2-b":  # the paper gives its errors against case a)'s
        a = PAPER["traj2-a"]
        return (
            f"expected: the paper reports errors a little smaller than case a)'s ({a['e_t']:g} m and {a['e_o']:g} "
            "rad); without feedback, what the damping gives up in the singular region is not recovered"
        )
    if "e_t" not in reported:
        return None
    return (
        f"expected: the paper reports {reported['e_t']:g} m and {reported['e_o']:g} rad for this case; without "
        "feedback, what the damping gives up in the singular region is not recovered"
    )


#: The report's extra runs: the paper's remedy of eq. 27, the shaped feedback gain, on the two feedback cases,
#: which follow the text of Section V (K = 12 I by eqs. 25-26).
SHAPED = {"traj1-dls-fb": "traj1-dls-fb-shaped", "traj1-wdls-fb": "traj1-wdls-fb-shaped"}
#: The sentences of the paper the feedback cases follow (``docs/method.md``, section 6).
FEEDBACK_READING = (
    'Section V: "The same experiments were repeated with a feedback correction term according to (25) and (26) '
    'with K = diag(12...12)". It names K, not K0, and cites (25) and (26), not the shaping of (27); and '
    'Section III-D motivates rho = 0 inside the singular region by what this case shows: "if a velocity is '
    "assigned along a near-degenerate direction and a nonzero gain is used for the feedback correction term, "
    "the error e will eventually approach zero; however, the resulting joint velocities may cause the "
    'manipulator to reach the joint limits".'
)


#: What speaks for the other reading, the shaped gain of eq. 27, in the paper's words.
SHAPED_READING = (
    'Section III-D says "it is important to have rho = 0 inside the singular region" and that "interpolation had '
    'to be performed when epsilon < sigma6 < 4 epsilon", and Section V says the error "converged to zero after '
    'leaving the singular region", which a gain that is zero inside it gives.'
)


def shaped_case(base: Case) -> Case:
    """``base``, a feedback case of the paper, with the gain shaping rho of eq. 27 (the paper's remedy)."""
    from dataclasses import replace

    return base.replace(name=SHAPED[base.name], ik=replace(base.ik, gain_shaping=True))


@dataclass
class Row:
    case: str
    quantity: str
    paper: str
    ours: str
    verdict: str  # "agrees", "same magnitude", "differs": the worst of ``parts``
    note: str
    parts: tuple[tuple[str, str], ...] = ()
    """Each rule of :data:`CRITERIA` the row was judged by, with the verdict it gave."""

    @property
    def criteria(self) -> str:
        return ", ".join(name for name, _ in self.parts)


@dataclass
class Report:
    rows: list[Row] = field(default_factory=list)
    """The reported quantities, the feedback cases read as the text has them (K = 12 I by eqs. 25-26)."""
    derived: list[Row] = field(default_factory=list)
    shaped_rows: list[Row] = field(default_factory=list)
    """The feedback cases' rows under the other reading, the shaped gain of eq. 27."""

    def shaped_reading(self) -> list[Row]:
        """:attr:`rows` with the feedback cases' rows of the shaped reading in place of the text's."""
        shaped = {(r.case, r.quantity): r for r in self.shaped_rows}
        return [shaped.get((r.case, r.quantity), r) for r in self.rows]

    def tally(self, rows: list[Row] | None = None) -> dict[str, int]:
        """How many reported quantities get each verdict (of :attr:`rows`, or of ``rows``)."""
        rows = self.rows if rows is None else rows
        return {v: sum(r.verdict == v for r in rows) for v in VERDICTS}

    def tally_text(self, rows: list[Row] | None = None) -> str:
        """The tally as "agree / same magnitude / differ"."""
        return " / ".join(str(count) for count in self.tally(rows).values())


#: The verdict bands.  A simulated value "agrees" with the paper's within this factor (20%), and has the
#: "same magnitude" within the second; beyond, it "differs".
AGREE_FACTOR = 1.2
SAME_MAGNITUDE_FACTOR = 2.0
#: A time (a singularity, a crossing, the end of an interval) "agrees" within the first of these of the paper's,
#: about four control periods, and has the "same magnitude" within the second [s].
AGREE_TIME_S = 0.05
SAME_MAGNITUDE_TIME_S = 0.15
#: An estimate "misses" a singularity where it stays above this many times the true sigma6 there.
MISSED_FACTOR = 2.0
VERDICTS = ("agrees", "same magnitude", "differs")

#: Every rule a verdict is rendered from, by name, as the page states it; each row names the rules it was judged
#: by, and the worst verdict of its parts is the row's.
CRITERIA = {
    "ratio": f"agrees within a factor {AGREE_FACTOR:g} of the paper's value, same magnitude within a factor "
    f"{SAME_MAGNITUDE_FACTOR:g}, else differs",
    "bound": f"a value the paper gives as a bound: agrees below it, same magnitude below {SAME_MAGNITUDE_FACTOR:g}x "
    "it, else differs",
    "time": f"a time: agrees within {AGREE_TIME_S:g} s of the paper's, same magnitude within "
    f"{SAME_MAGNITUDE_TIME_S:g} s, else differs",
    "interval": "an interval: each end by the time rule, the worse end decides",
    "present": "an event the paper reports (a saturation, a detected crossing): agrees where it happens in the run, "
    "else differs",
    "absent": "an event the paper reports absent (a feasible run, no saturation): agrees where it does not happen, "
    "else differs",
    "lower": f"a value the paper reports much lower than another: agrees at least {SAME_MAGNITUDE_FACTOR:g}x lower, "
    f"same magnitude at least {AGREE_FACTOR:g}x lower, else differs",
    "missed": f"a missed singularity: agrees where the estimate stays above {MISSED_FACTOR:g}x the true sigma6 there "
    "and detects no crossing, else differs",
    "converges": f"an error the paper reports converging to zero: agrees where the run ends within "
    f"{REACHED_TOLERANCE_M * 1e3:g} mm and {REACHED_TOLERANCE_RAD:g} rad of its target, else differs",
    "contrast": f"a contrast the paper draws between two runs: agrees where the two differ by at least "
    f"{SAME_MAGNITUDE_FACTOR:g}x the way the paper says, else differs",
    "smaller": "a value the paper reports smaller than another's: agrees where it is, else differs",
}


def judge_ratio(ours: float, paper: float) -> str:
    ratio = ours / paper
    if 1.0 / AGREE_FACTOR <= ratio <= AGREE_FACTOR:
        return "agrees"
    return "same magnitude" if 1.0 / SAME_MAGNITUDE_FACTOR <= ratio <= SAME_MAGNITUDE_FACTOR else "differs"


def _ratio_verdict(ours: float, paper: float) -> tuple[str, str]:
    return judge_ratio(ours, paper), f"{ours / paper:.2f}x the paper's value"


def _bound_verdict(ours: float, bound: float) -> str:
    """A value the paper reports only as "below ``bound``"."""
    return "agrees" if ours < bound else "same magnitude" if ours < SAME_MAGNITUDE_FACTOR * bound else "differs"


def _time_verdict(ours_s: float, paper_s: float) -> str:
    gap = abs(ours_s - paper_s)
    return "agrees" if gap <= AGREE_TIME_S else "same magnitude" if gap <= SAME_MAGNITUDE_TIME_S else "differs"


def _lower_verdict(times_lower: float) -> str:
    return (
        "agrees"
        if times_lower >= SAME_MAGNITUDE_FACTOR
        else "same magnitude"
        if times_lower >= AGREE_FACTOR
        else ("differs")
    )


def _event(happens: bool) -> str:
    return "agrees" if happens else "differs"


#: The rules of :data:`CRITERIA` as functions of the measured (and reported) values.
JUDGE = {
    "ratio": judge_ratio,
    "bound": _bound_verdict,
    "time": _time_verdict,
    "interval": lambda ours, paper: _worst(_time_verdict(ours[0], paper[0]), _time_verdict(ours[1], paper[1])),
    "present": _event,
    "absent": lambda happens: _event(not happens),
    "lower": _lower_verdict,
    "missed": lambda ratio, crossings: _event(ratio > MISSED_FACTOR and not crossings),
    "converges": _event,
    "contrast": lambda times: _event(times >= SAME_MAGNITUDE_FACTOR),
    "smaller": _event,
}


def row(case: str, quantity: str, paper: str, ours: str, note: str, *parts: tuple) -> Row:
    """A row whose verdict is rendered from ``parts``, each ``(criterion, *the values it is applied to)`` of
    :data:`CRITERIA`: the worst of their verdicts."""
    verdicts = tuple((name, JUDGE[name](*values)) for name, *values in parts)
    return Row(case, quantity, paper, ours, _worst(*(v for _, v in verdicts)), note, verdicts)


def _worst(*verdicts: str) -> str:
    return max(verdicts, key=VERDICTS.index)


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


def _branch_gap(results: dict[str, CaseResult], joint: int = 3) -> float:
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
    the kinematic table the runs used."""
    rep = Report()
    S = {name: r.summary for name, r in results.items()}
    L = {name: r.logs for name, r in results.items()}
    add = rep.rows.append

    # --- Trajectory 1, no feedback -------------------------------------------------------------
    d, w = S["traj1-dls"], S["traj1-wdls"]
    eps = results["traj1-dls"].case.ik.epsilon
    peaks = {}
    for name, label in (("traj1-dls", "DLS"), ("traj1-wdls", "WDLS")):
        peak, joint = _peak(S[name])
        t_peak = float(L[name]["t"][int(np.argmax(np.abs(L[name]["qdot"][:-1, joint - 1])))])
        peaks[label] = (peak, joint, t_peak, _ratio_verdict(peak, PAPER["traj1-dls"]["peak_speed"]))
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
            _, phrase = _ratio_verdict(getattr(s, field_name), PAPER[case][key])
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

    # --- Trajectory 1, feedback: the text's reading (K = 12 I) in the table, the shaped reading beside it ------
    rows_unshaped = _feedback_rows(results, robot, desired_sigma6, "traj1-dls-fb", "traj1-wdls-fb")
    rows_shaped = _feedback_rows(results, robot, desired_sigma6, SHAPED["traj1-dls-fb"], SHAPED["traj1-wdls-fb"])
    rep.rows += rows_unshaped
    rep.shaped_rows = rows_shaped
    f, fs = S["traj1-dls-fb"], S[SHAPED["traj1-dls-fb"]]
    dq, dq_s = f.joint_displacement_rad, fs.joint_displacement_rad
    path = desired_path_configurations(results["traj1-dls-fb"].case, L["traj1-dls-fb"]["p_desired"], robot)
    path_dq = path[-1] - path[0]

    # --- Trajectory 2 ---------------------------------------------------------------------------
    a, b = S["traj2-a"], S["traj2-b"]
    crossings = a.sigma_crossings_s
    paper_cross = PAPER["traj2-a"]["crossings"]
    both = len(crossings) == len(paper_cross)
    crossing_parts = [("present", both), *(("time", x, y) for x, y in zip(crossings, paper_cross, strict=False))]
    close = both and all(_time_verdict(x, y) == "agrees" for x, y in zip(crossings, paper_cross, strict=True))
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
        _, phrase = _ratio_verdict(getattr(a, field_name), PAPER["traj2-a"][key])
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
    _, peak_phrase = _ratio_verdict(q1_peak, reported)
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

    # --- Derived comparisons ----------------------------------------------------------------------
    der = rep.derived.append
    ratio_t = d.final_translation_error_m / w.final_translation_error_m
    ratio_o = w.final_orientation_error_rad / d.final_orientation_error_rad
    der(
        Row(
            "T1",
            "translation error ratio DLS / WDLS",
            "about 20 (0.055 / 0.0025 = 22)",
            f"{ratio_t:.1f}",
            _ratio_verdict(ratio_t, PAPER["traj1-dls"]["e_t"] / PAPER["traj1-wdls"]["e_t"])[0],
            "",
        )
    )
    der(
        Row(
            "T1",
            "orientation error ratio WDLS / DLS",
            "about 2 (0.12 / 0.06)",
            f"{ratio_o:.2f}",
            _ratio_verdict(ratio_o, PAPER["traj1-wdls"]["e_o"] / PAPER["traj1-dls"]["e_o"])[0],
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
    return rep


def table_cell(text: str) -> str:
    """Text for a Markdown table cell: a ``|`` in it would start a new column."""
    return str(text).replace("|", "\\|")


def _table(rows: list[Row], with_verdict: bool = True) -> list[str]:
    if with_verdict:
        out = [
            "| case | quantity | paper (robot) | simulation | verdict (criteria) | difference |",
            "|---|---|---|---|---|---|",
        ]
        cells = [(r.case, r.quantity, r.paper, r.ours, f"{r.verdict} ({r.criteria})", r.note) for r in rows]
    else:
        out = ["| case | quantity | paper | simulation |", "|---|---|---|---|"]
        cells = [(r.case, r.quantity, r.paper, r.ours) for r in rows]
    return out + ["| " + " | ".join(table_cell(c) for c in row) + " |" for row in cells]


FIGURES = (
    ("fig04_traj1_joint_angles.png", "Fig. 4: joint angles, Trajectory 1 without feedback; DLS solid, WDLS dashed."),
    ("fig04b_traj1_joint_velocities.png", "Joint velocities, Trajectory 1 without feedback, speed limits dash-dotted."),
    (
        "fig05_traj1_errors_singular_values.png",
        "Fig. 5: error norms and the two smallest singular values "
        "(estimate thin, full SVD thick, sigma6 on the desired path dotted), Trajectory 1 without feedback.",
    ),
    ("fig06_traj1_fb_joint_angles.png", "Fig. 6: joint angles, Trajectory 1 with feedback; DLS solid, WDLS dashed."),
    ("fig06b_traj1_fb_joint_velocities.png", "Joint velocities, Trajectory 1 with feedback."),
    (
        "fig07_traj1_fb_errors_singular_values.png",
        "Fig. 7: error norms and singular values, Trajectory 1 with feedback.",
    ),
    ("fig08_traj2_joint_angles.png", "Fig. 8: joint angles, Trajectory 2; case a) solid, case b) dashed."),
    ("fig09_traj2_joint_velocities.png", "Fig. 9: joint velocities, Trajectory 2."),
    ("fig10_traj2_errors_singular_values.png", "Fig. 10: error norms and singular values, Trajectory 2."),
    (
        "traj1_dls_fb_gain_shaping.png",
        "Trajectory 1, DLS with feedback: K = 12 I as the text has it (solid), and the gain shaping of eq. 27, "
        "the paper's remedy (dashed).",
    ),
)


def render_markdown(
    report: Report, results: dict[str, CaseResult], figure_dir: str = "figures", open_questions: list[str] = ()
) -> str:
    """The report as Markdown (deterministic: no timings, no versions); ``open_questions`` are the lines of the
    section "What the model leaves open" (:mod:`irb_drake.studies.servo_study`)."""
    lines = [
        "# Section V of the paper, reproduced",
        "",
        f"Generated by `irb-drake reproduce` from {len(results) - len(SHAPED)} built-in case studies and the "
        f"paper's remedy of eq. 27 on the two feedback cases ({', '.join(f'`{n}`' for n in SHAPED.values())}); "
        "do not edit by hand.",
        "Paper: Chiaverini, Siciliano, Egeland, *Review of the damped least-squares inverse kinematics with "
        "experiments on an industrial robot manipulator*, IEEE TCST 2(2), 1994. The paper's numbers come from "
        "the real IRb 2000; ours from the Drake diagram with ideal joint-increment servos (speed and range "
        f"saturation, no dynamics) at T = {CONTROL_PERIOD_S * 1e3:g} ms and the reconstructed kinematic table of "
        "`docs/method.md`.",
        "",
        "**Two readings of the feedback, neither settled.** `traj1-dls-fb` and `traj1-wdls-fb` use the feedback "
        "correction of eqs. 25-26 with K = 12 I (`gain_shaping = false`), as the text of Section V has it; the "
        "shaped gain of eq. 27 runs beside them (`traj1-dls-fb-shaped`, `traj1-wdls-fb-shaped`). For the first: "
        + FEEDBACK_READING
        + " For the second: "
        + SHAPED_READING,
        "",
        "## How a verdict is given",
        "",
        "Every verdict is rendered in code from these rules (`irb_drake.studies.paper_report.CRITERIA`); a row "
        "names the rules it was judged by, and the worst of their verdicts is the row's.",
        "",
        "| criterion | rule |",
        "|---|---|",
        *(f"| {name} | {table_cell(text)} |" for name, text in CRITERIA.items()),
        "",
        "## Reported quantities",
        "",
        *_table(report.rows),
        "",
        "## The feedback under the other reading",
        "",
        "The rows of the feedback cases with the shaped gain of eq. 27 in place of K = 12 I:",
        "",
        *_table(report.shaped_rows),
        "",
        "| reading | agree / same magnitude / differ |",
        "|---|---|",
        f"| K = 12 I, eqs. 25-26 (the table above) | {report.tally_text()} |",
        f"| the shaped gain of eq. 27 | {report.tally_text(report.shaped_reading())} |",
        "",
        "Neither reading reproduces every row: the unshaped gain gives DLS's saturation of joints 4 and 6 and "
        "their turn, but saturates WDLS too; the shaped gain keeps WDLS feasible, but DLS then neither saturates "
        "nor turns. The turn of about +-pi has another reading: the two DLS runs end on the two wrist branches, "
        f"and joint 4 ends {_branch_gap(results):.2f} rad apart in them, joint 6 {_branch_gap(results, 5):.2f} rad.",
        "",
        "## Derived comparisons",
        "",
        *_table(report.derived, with_verdict=False),
        "",
        "## Runs",
        "",
        "| case | final translation error [m] | final orientation error [rad] | peak joint speeds 1..6 [rad/s] "
        "| smallest sigma6 (at) | crossings |",
        "|---|---|---|---|---|---|",
    ]
    for name, r in results.items():
        s = r.summary
        peaks = " ".join(f"{x:.2f}" for x in s.peak_joint_speed_rad_s)
        crossings = ", ".join(f"{x:.3f}" for x in s.sigma_crossings_s) or "none"
        lines.append(
            f"| {name} | {s.final_translation_error_m:.4f} | {s.final_orientation_error_rad:.4f} | {peaks} "
            f"| {s.min_sigma6:.4f} ({s.time_of_min_sigma6_s:.3f} s) | {crossings} |"
        )
    counts = report.tally()
    lines += [
        "",
        f"Of {len(report.rows)} reported quantities, {counts['agrees']} agree, {counts['same magnitude']} have the "
        f"same magnitude and {counts['differs']} {'differs' if counts['differs'] == 1 else 'differ'}, the feedback "
        f"read as the text has it ({report.tally_text(report.shaped_reading())} with the shaped gain of eq. 27), "
        'by the rules of "How a verdict is given".',
        "",
        "## Figures",
        "",
    ]
    for file, caption in FIGURES:
        lines += [f"![{caption}]({figure_dir}/{file})", "", f"*{caption}*", ""]
    if open_questions:
        lines += ["## What the model leaves open", "", *open_questions, ""]
    lines += [
        "## Reproduce",
        "",
        "```bash",
        "irb-drake reproduce --out runs/reproduce        # this report, figures and every case's logs",
        "irb-drake reproduce --docs docs                 # refresh docs/results.md and docs/figures",
        "```",
        "",
    ]
    return "\n".join(lines)
