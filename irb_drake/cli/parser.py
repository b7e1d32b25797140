"""The ``irb-drake`` parser: its commands and their options, each bound to its handler."""

from __future__ import annotations

import argparse

from irb_drake.cli.case_commands import (
    cmd_animate,
    cmd_compare,
    cmd_diagram,
    cmd_fit,
    cmd_reproduce,
    cmd_run,
    cmd_teleop,
)
from irb_drake.cli.measure_commands import cmd_bench, cmd_soak, cmd_sweep
from irb_drake.cli.options import Parser, add_ik_options, add_meshcat_options, add_out_options, add_study_options
from irb_drake.cli.study_commands import cmd_study, cmd_study_report, cmd_study_scale, cmd_study_verify
from irb_drake.io.output_marker import tool_version


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="irb-drake",
        description="Damped least-squares inverse kinematics of the ABB IRb 2000 (Chiaverini et al. 1994) in Drake.",
    )
    parser.add_argument("--version", action="version", version=f"irb-drake {tool_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    _add_case_commands(sub)
    _add_measure_commands(sub)
    _add_study_commands(sub)
    return parser


def _add_case_commands(sub) -> None:
    """The commands on the paper's cases or one of the user's (:mod:`irb_drake.cli.case_commands`)."""
    run = sub.add_parser("run", help="simulate one case study and write summary.json, log.npz and run.png")
    run.add_argument("case", metavar="CASE", help="built-in case name (traj1-dls, ..., traj2-b) or a TOML case file")
    add_out_options(run, "runs/<case name>")
    run.add_argument("--no-figure", action="store_true", help="write no run.png (matplotlib takes about a second)")
    run.set_defaults(func=cmd_run)
    rep = sub.add_parser("reproduce", help="run the paper's case studies; write figures, logs and report.md")
    add_out_options(rep, "runs/reproduce", "also refresh DIR/results.md and DIR/figures (e.g. docs)")
    rep.set_defaults(func=cmd_reproduce)
    dia = sub.add_parser("diagram", help="draw the case-study Diagram (Graphviz .dot and .svg)")
    add_out_options(dia, "runs/diagram", "also refresh the drawings in DIR (e.g. diagrams)")
    dia.set_defaults(func=cmd_diagram)
    ani = sub.add_parser("animate", help="replay a case in Meshcat and save a self-contained HTML page")
    ani.add_argument("case", metavar="CASE", help="built-in case name or a TOML case file")
    ani.add_argument("--out", metavar="FILE.html", required=True, help="the HTML file to write (replaced if it exists)")
    add_meshcat_options(ani, port=False)
    ani.set_defaults(func=cmd_animate)
    tel = sub.add_parser("teleop", help="drive the arm live in Meshcat with end-effector velocity sliders")
    add_ik_options(tel)
    tel.add_argument("--q0", type=float, nargs="+", metavar="Q", help="start joint angles [rad], one per joint")
    tel.add_argument("--case", metavar="FILE", help="the arm and start of a TOML case file (its [robot] table)")
    tel.add_argument("--model", metavar="FILE", help="another arm's URDF or SDF (with --frame)")
    tel.add_argument("--frame", metavar="NAME", help="--model's end-effector frame")
    tel.add_argument("--base", metavar="NAME", help="--model's base frame (default: the parent of its first joint)")
    tel.add_argument("--package", metavar="NAME=FOLDER", action="append", help="a package:// folder of --model")
    tel.add_argument("--duration", type=float, help="stop after this many simulated seconds (default: run until Quit)")
    add_meshcat_options(tel, port=True)
    tel.set_defaults(func=cmd_teleop)
    com = sub.add_parser("compare", help="every singularity-handling scheme on Trajectories 1 and 2")
    add_out_options(com, "runs/compare", "also refresh DIR/comparison.md and DIR/figures (e.g. docs)")
    com.set_defaults(func=cmd_compare)
    fit = sub.add_parser("fit", help="search the reconstructed table and the servo against the paper's quantities")
    add_out_options(fit, "runs/fit", "also refresh DIR/reconstruction_fit.md and its figure (e.g. docs)")
    fit.set_defaults(func=cmd_fit)


def _add_measure_commands(sub) -> None:
    """The measurements: the bench, the sweep and the soak (:mod:`irb_drake.cli.measure_commands`)."""
    ben = sub.add_parser("bench", help="per-cycle cost vs Drake's differential IK, real-time factor, batch engine")
    ben.add_argument("--json", metavar="FILE", help="also write the measurements as JSON")
    ben.add_argument("--markdown", metavar="FILE", help="write the report, e.g. docs/benchmarks.md")
    ben.add_argument(
        "--no-start-times",
        action="store_true",
        help="skip the start-time runs (new processes; about 10 s of the bench)",
    )
    ben.add_argument(
        "--quick",
        action="store_true",
        help="a few seconds: fewer repeats and batch runs, no start times (a check, not a measurement to quote)",
    )
    ben.set_defaults(func=cmd_bench)
    swp = sub.add_parser("sweep", help="scan epsilon, lambda_max, w_min on Trajectory 1 with the batch engine")
    add_out_options(swp, "runs/sweep", "also refresh DIR/figures/sweep_traj1.{csv,png} (e.g. docs)")
    for name in ("epsilon", "lambda_max", "w_min"):
        swp.add_argument(f"--{name.replace('_', '-')}", dest=name, metavar="START:STOP:COUNT", help=f"grid of {name}")
    swp.set_defaults(func=cmd_sweep)
    sok = sub.add_parser("soak", help="long teleoperation run through the singularities, with checks")
    sok.add_argument("--cycles", type=int, default=100_000, help="control periods to run (default: %(default)s)")
    sok.add_argument("--seed", type=int, default=0, help="seed of the simulated operator, >= 0 (default: %(default)s)")
    sok.add_argument("--markdown", metavar="FILE", help="write the report, e.g. docs/robustness.md")
    sok.set_defaults(func=cmd_soak)


def _add_study_commands(sub) -> None:
    """The Monte Carlo study, its report, its check and its scaling (:mod:`irb_drake.cli.study_commands`)."""
    sty = sub.add_parser("study", help="Monte Carlo study through the singularities, on Dask; Parquet and study.md")
    add_study_options(sty)
    sty.set_defaults(func=cmd_study)
    srp = sub.add_parser("study-report", help="make a study's study.md and figures again from its files alone")
    srp.add_argument("dir", metavar="DIR", help="the study folder")
    srp.set_defaults(func=cmd_study_report)
    svf = sub.add_parser("study-verify", help="check every file of a study against its ledger, chunks.jsonl")
    svf.add_argument("dir", metavar="DIR", help="the study folder")
    svf.set_defaults(func=cmd_study_verify)
    scl = sub.add_parser("study-scale", help="the study's runs/s in process and on local Dask workers")
    from irb_drake.montecarlo.cli_options import DEFAULT_CLUSTER_NODES, add_study_spec_options

    add_study_spec_options(scl)
    scl.add_argument(
        "--cluster-nodes",
        type=int,
        default=DEFAULT_CLUSTER_NODES,
        help="machines like this one in the projected cluster (default: %(default)s)",
    )
    scl.add_argument("--repeats", type=int, default=3, help="times each place runs the study (default: %(default)s)")
    scl.add_argument(
        "--report-runs",
        type=int,
        default=10**6,
        help="runs of the replicated dataset whose report's memory is measured (default: %(default)s)",
    )
    scl.add_argument("--markdown", metavar="FILE", help="write the report, e.g. docs/study_scale.md")
    scl.set_defaults(func=cmd_study_scale)
