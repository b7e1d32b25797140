"""``docs/results.md`` and ``report.md``: the report's rows as Markdown tables, with the figures."""

from __future__ import annotations

from irb_drake.io.report_template import render, table_rows
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.sim.simulation import CaseResult
from irb_drake.studies.paper_numbers import FEEDBACK_READING, SHAPED, SHAPED_READING
from irb_drake.studies.run_measures import branch_gap
from irb_drake.studies.verdicts import CRITERIA, Report, Row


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


def run_rows(results: dict[str, CaseResult]) -> list[tuple[str, ...]]:
    """A row per run: its final errors, peak joint speeds, smallest sigma6 (and when) and the crossings."""
    rows = []
    for name, r in results.items():
        s = r.summary
        rows.append(
            (
                name,
                f"{s.final_translation_error_m:.4f}",
                f"{s.final_orientation_error_rad:.4f}",
                " ".join(f"{x:.2f}" for x in s.peak_joint_speed_rad_s),
                f"{s.min_sigma6:.4f} ({s.time_of_min_sigma6_s:.3f} s)",
                ", ".join(f"{x:.3f}" for x in s.sigma_crossings_s) or "none",
            )
        )
    return rows


def render_markdown(
    report: Report, results: dict[str, CaseResult], figure_dir: str = "figures", open_questions: list[str] = ()
) -> str:
    """The report as Markdown (deterministic: no timings, no versions), from the template
    ``irb_drake/io/templates/results.md``; ``open_questions`` are the lines of the section "What the model leaves
    open" (:mod:`irb_drake.studies.servo_study`)."""
    counts = report.tally()
    figures = [f"![{caption}]({figure_dir}/{file})\n\n*{caption}*\n" for file, caption in FIGURES]
    return render(
        "results.md",
        case_count=len(results) - len(SHAPED),
        shaped_cases=", ".join(f"`{n}`" for n in SHAPED.values()),
        period_ms=f"{CONTROL_PERIOD_S * 1e3:g}",
        feedback_reading=FEEDBACK_READING,
        shaped_reading=SHAPED_READING,
        criteria_rows="\n".join(f"| {name} | {table_cell(text)} |" for name, text in CRITERIA.items()),
        reported_table="\n".join(_table(report.rows)),
        shaped_table="\n".join(_table(report.shaped_rows)),
        tally=report.tally_text(),
        shaped_tally=report.tally_text(report.shaped_reading()),
        joint4_gap_rad=f"{branch_gap(results):.2f}",
        joint6_gap_rad=f"{branch_gap(results, 5):.2f}",
        derived_table="\n".join(_table(report.derived, with_verdict=False)),
        run_rows=table_rows(run_rows(results)),
        row_count=len(report.rows),
        agrees=counts["agrees"],
        same_magnitude=counts["same magnitude"],
        differs=f"{counts['differs']} {'differs' if counts['differs'] == 1 else 'differ'}",
        figures="\n".join(figures),
        open_questions="".join(f"{line}\n" for line in ["## What the model leaves open", "", *open_questions, ""])
        if open_questions
        else "",
    )
