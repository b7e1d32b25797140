"""``irb-drake reproduce``: run the paper's case studies, write figures, logs and the report."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from irb_drake.analysis.desired_path import desired_path_sigma6
from irb_drake.io.cases import BUILTIN_CASES, Case
from irb_drake.io.outputs import Writer, text_writer, write_into, write_tree
from irb_drake.io.run_files import run_writers
from irb_drake.sim.simulation import CaseResult, run_case
from irb_drake.studies.paper_report import ABLATION, FIGURES, ablation_case, build_report, render_markdown
from irb_drake.viz.paper_figures import Curve, plot_errors_and_singular_values, plot_joint_angles, plot_joint_velocities

LOG_FORMATS = ("npz", "csv", "mat")


def reproduction_cases() -> list[Case]:
    """The six built-in cases and the gain-shaping ablation."""
    return [*BUILTIN_CASES.values(), ablation_case(BUILTIN_CASES["traj1-dls-fb"])]


def run_all(cases: Iterable[Case], progress: Callable[[str], None] = print) -> dict[str, CaseResult]:
    """Run each case, reporting one progress line per case."""
    cases = list(cases)
    results = {}
    for i, case in enumerate(cases, start=1):
        result = run_case(case)
        results[case.name] = result
        progress(
            f"[{i}/{len(cases)}] {case.name}: {result.summary.final_time_s:.3f} s simulated "
            f"in {result.wall_time_s:.2f} s wall time"
        )
    return results


def desired_path_sigma6_of(results: dict[str, CaseResult]) -> dict[str, np.ndarray]:
    """sigma6 on the desired path (exact IK) for the Trajectory 1 runs, drawn in Figs. 5 and 7."""
    return {name: desired_path_sigma6(r.case, r.logs) for name, r in results.items() if name.startswith("traj1")}


def report_markdown(results: dict[str, CaseResult]) -> str:
    """The report text for these results (what ``report.md`` and ``docs/results.md`` hold)."""
    return render_markdown(build_report(results, desired_path_sigma6_of(results)), results)


def _curves(results, desired, names, labels) -> list[Curve]:
    return [
        Curve(
            label,
            results[n].logs,
            results[n].case.ik.epsilon,
            estimates_sigma5=results[n].case.ik.estimator == "two",
            desired_path_sigma6=desired.get(n),
        )
        for n, label in zip(names, labels, strict=True)
    ]


def figure_writers(results: dict[str, CaseResult], desired) -> dict[str, Callable[[Path], None]]:
    """One writer per figure of :data:`irb_drake.studies.paper_report.FIGURES`."""
    t1 = ("traj1-dls", "traj1-wdls")
    t1fb = ("traj1-dls-fb", "traj1-wdls-fb")
    t2 = ("traj2-a", "traj2-b")
    schemes = ("DLS", "WDLS")
    t2_labels = ("a) two estimates", "b) sigma6 only")
    plans = {
        "fig04_traj1_joint_angles.png": (plot_joint_angles, t1, schemes, "Trajectory 1, no feedback: joint angles"),
        "fig04b_traj1_joint_velocities.png": (
            plot_joint_velocities,
            t1,
            schemes,
            "Trajectory 1, no feedback: joint velocities",
        ),
        "fig05_traj1_errors_singular_values.png": (
            plot_errors_and_singular_values,
            t1,
            schemes,
            "Trajectory 1, no feedback: errors and singular values",
        ),
        "fig06_traj1_fb_joint_angles.png": (
            plot_joint_angles,
            t1fb,
            schemes,
            "Trajectory 1, feedback K = 12 I: joint angles",
        ),
        "fig06b_traj1_fb_joint_velocities.png": (
            plot_joint_velocities,
            t1fb,
            schemes,
            "Trajectory 1, feedback K = 12 I: joint velocities",
        ),
        "fig07_traj1_fb_errors_singular_values.png": (
            plot_errors_and_singular_values,
            t1fb,
            schemes,
            "Trajectory 1, feedback: errors and singular values",
        ),
        "fig08_traj2_joint_angles.png": (plot_joint_angles, t2, t2_labels, "Trajectory 2 (DLS): joint angles"),
        "fig09_traj2_joint_velocities.png": (
            plot_joint_velocities,
            t2,
            t2_labels,
            "Trajectory 2 (DLS): joint velocities",
        ),
        "fig10_traj2_errors_singular_values.png": (
            plot_errors_and_singular_values,
            t2,
            t2_labels,
            "Trajectory 2 (DLS): errors and singular values",
        ),
        "ablation_traj1_dls_fb_gain_shaping.png": (
            plot_joint_velocities,
            ("traj1-dls-fb", ABLATION),
            ("rho of eq. 27", "rho = 1 (no shaping)"),
            "Trajectory 1, DLS with feedback: gain shaping on and off",
        ),
    }
    assert set(plans) == {name for name, _ in FIGURES}

    def writer(plot, names, labels, title):
        return lambda path: plot(_curves(results, desired, names, labels), title, path)

    return {name: writer(*plan) for name, plan in plans.items()}


def reproduce(
    out_dir: Path | None,
    docs_dir: Path | None = None,
    cases: Iterable[Case] | None = None,
    progress: Callable[[str], None] = print,
) -> dict[str, CaseResult]:
    """Run the cases and write ``out_dir``: ``report.md``, ``figures/`` and one folder per case.

    ``out_dir`` is written as a whole, replacing an old one (see
    :func:`irb_drake.io.outputs.write_tree`).  With ``docs_dir`` the files
    ``docs_dir/results.md`` (the same report) and ``docs_dir/figures/*.png``
    are refreshed too.  Check the places first with
    :func:`irb_drake.io.outputs.check_output_dir` and ``check_docs_dir``.
    """
    start = time.perf_counter()
    results = run_all(cases if cases is not None else reproduction_cases(), progress)
    desired = desired_path_sigma6_of(results)
    markdown = render_markdown(build_report(results, desired), results)
    figures = {f"figures/{name}": write for name, write in figure_writers(results, desired).items()}
    if out_dir is not None:
        tree: dict[str, Writer] = {"report.md": text_writer(markdown), **figures}
        for name, result in results.items():
            tree.update({f"{name}/{file}": write for file, write in run_writers(result, LOG_FORMATS).items()})
        write_tree(out_dir, tree)
        progress(
            f"wrote {out_dir / 'report.md'}, {len(figures)} figures and summary.json, log.npz/.csv/.mat "
            f"of {len(results)} cases under {out_dir}"
        )
    if docs_dir is not None:
        write_into(docs_dir, {"results.md": text_writer(markdown), **figures})
        progress(f"wrote {docs_dir / 'results.md'} and {len(figures)} figures in {docs_dir / 'figures'}")
    progress(f"reproduce finished in {time.perf_counter() - start:.1f} s")
    return results
