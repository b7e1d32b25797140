"""The ``irb-drake`` command line.

Bad input exits with code 2 and one line ``error: <field>: <what is wrong>``
on standard error, before any file is written: every output place is checked
before anything is simulated (:mod:`irb_drake.io.outputs`).  A run that faulted
exits with code 1; an I/O failure while writing (a full disk) gives one line
and code 1; a study whose Dask scheduler went away gives one line and code 3
(its finished chunks are kept for ``--resume``); Ctrl-C gives one line and code 130, SIGTERM code 143, and neither
leaves partial output behind.  Output piped into a program that stops reading
(``| head``) ends quietly.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import os
import shlex
import signal
import sys
import time
from pathlib import Path

from irb_drake import interrupts
from irb_drake.errors import InputError, quote
from irb_drake.io.outputs import (
    OutputDir,
    check_docs_dir,
    check_output_dir,
    check_output_file,
    text_writer,
    tool_version,
    write_file,
    write_into,
)
from irb_drake.io.servers import (
    DEFAULT_CONNECT_TIMEOUT_S,
    DEFAULT_MESHCAT_HOST,
    DEFAULT_MESHCAT_PORT,
    DEFAULT_WAIT_FOR_WORKERS_S,
)
from irb_drake.io.validation import check_integer, check_number

#: Exit codes.
EXIT_FAILED = 1
EXIT_INPUT_ERROR = 2
EXIT_SCHEDULER_LOST = 3
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143
EXIT_BROKEN_PIPE = 141


class _Parser(argparse.ArgumentParser):
    """argparse, but usage errors are one line in the project's error format."""

    def error(self, message: str):
        raise InputError("arguments", message)


def _format_joint_values(values, names, fmt: str = "{:.2f}") -> str:
    return "  ".join(f"{name}: {fmt.format(v)}" for name, v in zip(names, values, strict=True))


def _format_intervals(intervals, names) -> str:
    """``(joint, start, end)`` intervals, the joints 1..n, by the model's joint names."""
    if not intervals:
        return "none"
    return ", ".join(f"{names[j - 1]} {a:.3f}-{b:.3f} s" for j, a, b in intervals)


def print_summary(summary, wall_time_s: float, expected: str | None = None) -> None:
    """A short human summary of one run; ``expected`` says why a built-in case ends short of its target."""
    s = summary
    print(
        f"{s.case}: {s.steps} steps of {s.period_s * 1e3:g} ms "
        f"({s.final_time_s:g} s simulated in {wall_time_s:.2f} s wall time)"
    )
    print(
        f"  final error: translation {s.final_translation_error_m:.4f} m, "
        f"orientation {s.final_orientation_error_rad:.4f} rad"
    )
    print(f"  peak joint speed [rad/s]: {_format_joint_values(s.peak_joint_speed_rad_s, s.joint_names)}")
    print(f"  speed saturation: {_format_intervals(s.saturation_intervals_s, s.joint_names)}")
    if s.range_limit_intervals_s:
        print(f"  joint range limits: {_format_intervals(s.range_limit_intervals_s, s.joint_names)}")
    if s.target_reached:
        print("  target: reached")
    else:
        if s.target_reachable is None:
            why = f" ({s.target_unreachable_reason})"
        else:
            why = "" if s.target_reachable else f" (out of reach: {s.target_unreachable_reason})"
        print(
            f"  target not reached: {s.final_translation_error_m:.4f} m and "
            f"{s.final_orientation_error_rad:.4f} rad from the final pose{why}"
        )
        if expected is not None:
            print(f"    {expected}")
    for a, b, names in s.fault_intervals_s:
        print(f"  FAULT {a:.3f}-{b:.3f} s: {', '.join(names)} (zero increments commanded)")
    crossings = ", ".join(f"{t:.3f} s" for t in s.sigma_crossings_s) or "none"
    print(
        f"  smallest sigma6 {s.min_sigma6:.4f} at {s.time_of_min_sigma6_s:.3f} s; "
        f"estimate crossings: {crossings}; largest sigma6 estimate error {s.max_sigma6_estimate_error:.2e}"
    )


#: A run shows its progress on a terminal once it has taken this long [s].
PROGRESS_AFTER_S = 2.0


class _TerminalProgress:
    """A progress callback for :func:`irb_drake.sim.simulation.run_case` that keeps one line on standard error
    once the run has taken :data:`PROGRESS_AFTER_S`; :meth:`clear` removes it (at the end, or on an interrupt,
    so that an error line starts a line of its own)."""

    def __init__(self, name: str):
        self.name, self.start, self.width = name, time.monotonic(), 0

    def __call__(self, t_s: float, end_s: float) -> None:
        elapsed = time.monotonic() - self.start
        if elapsed < PROGRESS_AFTER_S:
            return
        line = f"{self.name}: {t_s:.2f} of {end_s:.2f} s simulated, {t_s / elapsed:.2f}x real time (Ctrl-C stops)"
        print("\r" + line.ljust(self.width), end="", file=sys.stderr, flush=True)
        self.width = max(self.width, len(line))

    def clear(self) -> None:
        if self.width:
            print("\r" + " " * self.width + "\r", end="", file=sys.stderr, flush=True)
            self.width = 0


def _out_dir(args, default: Path) -> OutputDir:
    """The command's ``--out`` directory, checked; an output of the tool's at the default place is replaced whole."""
    if args.out is None:
        return check_output_dir("--out", default, owned=True, command=args.command_line)
    return check_output_dir("--out", args.out, force=args.force, command=args.command_line)


def _docs_dir(args) -> Path | None:
    return check_docs_dir("--docs", args.docs) if args.docs else None


def _written(files) -> str:
    return "wrote " + ", ".join(str(f) for f in files)


def _cmd_run(args) -> int:
    from irb_drake.io.cases import load_case
    from irb_drake.io.run_files import run_writers
    from irb_drake.sim.simulation import run_case
    from irb_drake.studies.paper_report import expected_outcome

    case = load_case(args.case)
    out_dir = _out_dir(args, Path("runs") / case.name)
    progress = _TerminalProgress(case.name) if sys.stderr.isatty() else None
    try:
        result = run_case(case, progress=progress)
    finally:
        if progress is not None:
            progress.clear()
    files = out_dir.write(run_writers(result))
    print_summary(result.summary, result.wall_time_s, expected_outcome(case))
    print("  " + _written(files))
    if result.summary.fault_count:
        print(f"error: run: {result.summary.fault_count} samples faulted (see above)", file=sys.stderr)
        return EXIT_FAILED
    return 0


def _cmd_reproduce(args) -> int:
    from irb_drake.studies.reproduce import reproduce

    out_dir = _out_dir(args, Path("runs") / "reproduce")
    reproduce(out_dir, _docs_dir(args))
    return 0


def _cmd_diagram(args) -> int:
    from irb_drake.viz.drawing import diagram_writers

    out_dir = _out_dir(args, Path("runs") / "diagram")
    docs = _docs_dir(args)
    writers, hint = diagram_writers()
    files = out_dir.write(writers)
    if docs is not None:
        files += write_into(docs, writers)
    print(_written(files))
    if hint:
        print(hint)
    return 0


def _cmd_animate(args) -> int:
    from irb_drake.io.cases import load_case
    from irb_drake.sim.simulation import case_model
    from irb_drake.viz.meshcat_robot import start_meshcat
    from irb_drake.viz.replay import animate_case, write_animation

    case = load_case(args.case)
    case_model(case)  # a bad [robot] table is one line before anything starts
    out = check_output_file("--out", args.out, suffixes=(".html", ".htm"))
    meshcat = start_meshcat(args.host, None)
    animation = animate_case(case, meshcat)
    del meshcat  # the page is static: the server stops with its last reference (and a cycle in the replay)
    gc.collect()
    write_animation(animation, out)
    print(
        f"wrote {out}: {case.name} replayed in Meshcat ({animation.result.summary.steps} steps); "
        f"open it in a browser (add #t=0.5 to the address to pause at 0.5 s)"
    )
    return 0


def _cmd_compare(args) -> int:
    from irb_drake.io.machine import machine_description
    from irb_drake.studies.compare import comparison_markdown, plot_comparison, run_comparison

    out_dir = _out_dir(args, Path("runs") / "compare")
    docs = _docs_dir(args)
    if docs is not None:
        from irb_drake.schemes.kdl_wdls import import_pykdl

        try:
            import_pykdl()
        except ImportError as err:
            raise InputError("--docs", f"the KDL rows would become 'skipped': {err}") from None
    results = run_comparison()
    m = machine_description()
    writers = {
        f"figures/comparison_{title.lower().replace(' ', '')}.png": (lambda t, r: lambda p: plot_comparison(t, r, p))(
            title, runs
        )
        for title, runs in results.items()
    }
    writers["comparison.md"] = text_writer(comparison_markdown(results, f"{m['cpu']} ({m['cores']} cores)"))
    files = out_dir.write(writers)
    if docs is not None:
        files += write_into(docs, writers)
    print(_written(files))
    return 0


def _cmd_bench(args) -> int:
    import json

    from irb_drake.bench.benchmarks import benchmarks_markdown, run_benchmarks

    json_path = check_output_file("--json", args.json, suffixes=(".json",)) if args.json else None
    markdown_path = check_output_file("--markdown", args.markdown, suffixes=(".md",)) if args.markdown else None
    results = run_benchmarks(start_times=not args.no_start_times)
    files = []
    if json_path is not None:
        files.append(write_file(json_path, text_writer(json.dumps(results, indent=2) + "\n")))
    if markdown_path is not None:
        files.append(write_file(markdown_path, text_writer(benchmarks_markdown(results))))
    c, rt = results["cycle"], results["realtime"]
    ours, drake = c["ours"]["median_us"], c["drake_differential_ik"]["median_us"]
    batch = results["batch"]["cycles_per_s"]
    print(f"cycle median {ours:.1f} us ({ours / drake:.2f}x Drake's QP); batch {batch:,.0f} cycles/s")
    for name, s in rt.items():
        print(f"  {name}: {s['realtime_factor']:.0f}x real time")
    if files:
        print(_written(files))
    return 0


def _cmd_sweep(args) -> int:
    from irb_drake.studies.sweep import DEFAULT_GRID, parse_grid, run_sweep, sweep_writers

    grid = {name: parse_grid(getattr(args, name), name) for name in DEFAULT_GRID}
    grid = {name: DEFAULT_GRID[name] if values is None else values for name, values in grid.items()}
    out_dir = _out_dir(args, Path("runs") / "sweep")
    docs = _docs_dir(args)
    points, wall = run_sweep(grid=grid)
    title = f"Trajectory 1, weighted DLS: {len(points)} runs of the batch engine in {wall:.1f} s"
    writers = sweep_writers(points, title.split(":")[0] + f" ({len(points)} parameter sets)")
    files = out_dir.write(writers)
    if docs is not None:
        files += write_into(docs, {f"figures/{name}": write for name, write in writers.items()})
    best = min(points, key=lambda p: p.final_translation_error_m if p.peak_speed_fraction_of_limit < 0.999 else 1e9)
    print(
        f"{title}; most accurate without saturation: epsilon {best.epsilon:g}, lambda_max {best.lambda_max:g}, "
        f"w_min {best.w_min:g}: {best.final_translation_error_m:.4f} m at {best.peak_joint_speed_rad_s:.2f} rad/s"
    )
    print(_written(files))
    return 0


def _cmd_soak(args) -> int:
    from irb_drake.studies.soak import run_soak, soak_markdown, soak_passed

    cycles = check_integer("--cycles", args.cycles, minimum=1, maximum=10_000_000)
    seed = check_integer("--seed", args.seed, minimum=0, maximum=2**63 - 1)
    markdown = check_output_file("--markdown", args.markdown, suffixes=(".md",)) if args.markdown else None
    report = run_soak(cycles, seed=seed)
    failed = soak_passed(report.figures)
    for name, value in report.figures.items():
        print(f"  {name}: {value}")
    if markdown is not None:
        write_file(markdown, text_writer(soak_markdown(report, seed)))
        print(f"wrote {markdown}")
    print("soak passed" if not failed else "soak FAILED: " + "; ".join(failed))
    return 0 if not failed else EXIT_FAILED


def _cmd_study(args) -> int:
    from irb_drake.io.machine import machine_description
    from irb_drake.montecarlo.cli_options import study_spec, unavailable_diagram_schemes
    from irb_drake.montecarlo.execution import SchedulerLost, check_scheduler_address
    from irb_drake.montecarlo.study import prepare_out_dir, run_study

    if args.workers is not None and args.scheduler is not None:
        raise InputError("--workers", "give --workers or --scheduler, not both")
    workers = check_integer("--workers", args.workers, minimum=1, maximum=1024) if args.workers is not None else None
    scheduler = check_scheduler_address(args.scheduler) if args.scheduler is not None else None
    timeout = check_number("--connect-timeout", args.connect_timeout, minimum=0.1, maximum=3600.0, unit="s")
    wait = check_number("--wait-for-workers", args.wait_for_workers, minimum=0.1, maximum=86400.0, unit="s")
    spec = study_spec(args)
    docs = _docs_dir(args)
    owned = args.out is None
    out_dir = Path("runs") / "study" if owned else Path(args.out)
    place = prepare_out_dir(out_dir, spec, resume=args.resume, force=args.force, owned=owned, command=args.command_line)
    for note in place.notes:
        print(note, file=sys.stderr)
    try:
        result = run_study(
            spec, place, machine=machine_description(), workers=workers, scheduler=scheduler,
            connect_timeout_s=timeout, wait_for_workers_s=wait, docs=docs, progress=not args.no_progress,
            command=args.command_line,
        )  # fmt: skip
    except SchedulerLost as err:
        print(f"error: --scheduler: {err}", file=sys.stderr)
        return EXIT_SCHEDULER_LOST
    if spec.diagram_every and spec.robot is None:
        for name, why in unavailable_diagram_schemes().items():
            if name not in spec.diagram_schemes:
                print(f"note: {name} is left out of the Diagram subsample: its library cannot be loaded ({why})",
                      file=sys.stderr)  # fmt: skip
    if spec.robot is not None:
        from irb_drake.montecarlo.arm_trajectories import KIND_PROBE_DRAWS, SINGULAR_KINDS

        for kind in SINGULAR_KINDS:
            if kind not in spec.kinds:
                print(f"note: no {kind} singularity of the arm was found within its joint ranges in "
                      f"{KIND_PROBE_DRAWS} draws: its runs are left out", file=sys.stderr)  # fmt: skip
    e = result.execution
    print(
        f"study: {spec.runs} runs, {result.rows} rows; this invocation ran {e.chunks_run} chunks ({e.runs_run} runs) "
        f"{e.where} in {e.wall_s:.1f} s ({e.runs_per_s:.1f} runs/s)"
    )
    print(_written(result.files))
    return 0


def _cmd_study_report(args) -> int:
    from irb_drake.montecarlo.study import rebuild_report

    print(_written(rebuild_report(Path(args.dir), args.command_line)))
    return 0


def _cmd_study_verify(args) -> int:
    from irb_drake.montecarlo.study import open_study
    from irb_drake.montecarlo.verify import verify_study

    spec = open_study(Path(args.dir), "DIR")
    problems = verify_study(Path(args.dir), spec)
    for problem in problems:
        print(f"{args.dir}: {problem}")
    if problems:
        print(f"study-verify: {len(problems)} problem{'s' * (len(problems) > 1)} in {args.dir}", file=sys.stderr)
        return EXIT_FAILED
    print(f"study-verify: {args.dir} verifies: {spec.chunks} chunks, each file with its rows and SHA-256 as recorded")
    return 0


def _cmd_study_scale(args) -> int:
    from irb_drake.io.machine import machine_description
    from irb_drake.montecarlo.cli_options import study_spec
    from irb_drake.montecarlo.scale import measure_scale, scale_markdown

    spec = study_spec(args)
    nodes = check_integer("--cluster-nodes", args.cluster_nodes, minimum=1, maximum=1_000_000)
    markdown = check_output_file("--markdown", args.markdown, suffixes=(".md",)) if args.markdown else None
    repeats = check_integer("--repeats", args.repeats, minimum=1, maximum=100)
    report_runs = check_integer("--report-runs", args.report_runs, minimum=1, maximum=10**9)
    r = measure_scale(spec, cluster_nodes=nodes, repeats=repeats, report_runs=report_runs)
    for name, m in r["measured"].items():
        print(f"  {name}: {m['runs']} runs in {m['wall_s']:.1f} s after {m['startup_s']:.1f} s of start, "
              f"{m['runs_per_s']:.1f} runs/s (median of {repeats}; {m['runs_per_s_least']:.1f} to "
              f"{m['runs_per_s_most']:.1f})")  # fmt: skip
    memory = r["report_memory"]
    print(f"  report of {memory['runs']} runs: peak memory {memory['peak_rss_bytes'] / 1e9:.2f} GB")
    for runs, p in r["projections"].items():
        print(f"  {int(runs):.0e} runs: {p['hours_on_this_machine']:.1f} h here, "
              f"{p['hours_on_cluster']:.2f} h on {nodes} such machines, {p['dataset_gb']:.2f} GB")  # fmt: skip
    if markdown is not None:
        write_file(markdown, text_writer(scale_markdown(r, machine_description(), args.command_line)))
        print(f"wrote {markdown}")
    if not r["identical_datasets"]:
        print("error: study-scale: the three datasets differ", file=sys.stderr)
        return EXIT_FAILED
    return 0


def _cmd_fit(args) -> int:
    from irb_drake.io.cases import BUILTIN_CASES
    from irb_drake.studies.reconstruction_fit import (
        FIGURE,
        adoptable,
        fit_markdown,
        plot_loss,
        search,
        sign_variants,
        today_of,
    )
    from irb_drake.studies.reproduce import reproduction_cases

    out_dir = _out_dir(args, Path("runs") / "fit")
    docs = _docs_dir(args)
    evaluations = search(reproduction_cases())
    t1, t2 = BUILTIN_CASES["traj1-dls"], BUILTIN_CASES["traj2-a"]
    variants = sign_variants(t1, t2)
    writers = {
        "reconstruction_fit.md": text_writer(fit_markdown(evaluations, variants, t1.ik.epsilon)),
        FIGURE: lambda path: plot_loss(evaluations, path),
    }
    files = out_dir.write(writers)
    if docs is not None:
        files += write_into(docs, writers)
    best, today = evaluations[0], today_of(evaluations)
    print(
        f"fit: {len(evaluations)} candidates; best: {best.candidate.label()}, loss {best.loss:g} "
        f"(today's table: {today.loss:g}); {sum(adoptable(e, today) for e in evaluations)} candidates adoptable"
    )
    print(_written(files))
    return 0


def _ik_parameters(args):
    """IKParameters from the command-line options; errors name the option (``--w-min``)."""
    from irb_drake.io.parameters import IKParameters

    try:
        return IKParameters(
            scheme=args.scheme,
            epsilon=args.epsilon,
            lambda_max=args.lambda_max,
            w_min=args.w_min,
            feedback_gain=args.feedback_gain,
            estimator=args.estimator,
            gain_shaping=not args.no_gain_shaping,
            weighting=args.weighting,
        )
    except InputError as err:
        raise InputError("--" + err.field.removeprefix("ik.").replace("_", "-"), err.message) from None


def _teleop_arm(args):
    """The teleoperated arm and its start: the IRb 2000, a case file's arm, or ``--model FILE --frame NAME``."""
    import numpy as np

    from irb_drake.io.cases import load_case_file
    from irb_drake.io.validation import check_joint_positions
    from irb_drake.model.kinematics import IRB2000_KINEMATICS
    from irb_drake.model.plant_kinematics import PlantKinematics
    from irb_drake.sim.simulation import case_model
    from irb_drake.viz.teleop import DEFAULT_Q0

    if args.case is not None and args.model is not None:
        raise InputError("--case", "give --case or --model, not both")
    if (args.model is None) != (args.frame is None):
        raise InputError("--frame" if args.model is not None else "--model", "--model and --frame go together")
    if args.case is not None:
        case = load_case_file(Path(args.case))
        model, q0 = case_model(case), np.array(case.q0)
    elif args.model is not None:
        packages = {}
        for item in args.package or ():
            name, sep, folder = item.partition("=")
            if not (sep and name and folder):
                raise InputError("--package", f"must be NAME=FOLDER, got {quote(item)}")
            packages[name] = folder
        try:
            model = PlantKinematics.with_default_base(Path(args.model), args.frame, args.base, packages=packages)
        except InputError as err:  # the [robot] table's fields are these options here
            options = {"robot.end_effector_frame": "--frame", "robot.base_frame": "--base"}
            raise InputError(options.get(err.field, "--model"), err.message) from None
        q0 = np.clip(
            model.controlled_positions(model.default_positions), model.lower_limits_rad, model.upper_limits_rad
        )
    else:
        model, q0 = IRB2000_KINEMATICS, DEFAULT_Q0
    if args.q0 is not None:
        q0 = check_joint_positions("--q0", args.q0, model)
    return model, q0


def _cmd_teleop(args) -> int:
    from irb_drake.io.validation import check_number
    from irb_drake.viz.teleop import run_teleop

    params = _ik_parameters(args)
    model, q0 = _teleop_arm(args)
    duration = None
    if args.duration is not None:
        duration = check_number("--duration", args.duration, minimum=0.0, exclusive_minimum=True, unit="s")
    port = check_integer("--port", args.port, minimum=1, maximum=65535)
    run_teleop(params, q0, duration_s=duration, host=args.host, port=port, model=model)
    return 0


def _add_ik_options(parser) -> None:
    from irb_drake.io.parameters import IKParameters

    d = IKParameters()
    parser.add_argument("--scheme", default="wdls", help='"dls" or "wdls" (default: %(default)s)')
    parser.add_argument("--epsilon", type=float, default=d.epsilon, help="singular region size (default: %(default)s)")
    parser.add_argument("--lambda-max", type=float, default=d.lambda_max, help="largest damping (default: %(default)s)")
    parser.add_argument("--w-min", type=float, default=d.w_min, help="smallest wrist weight (default: %(default)s)")
    parser.add_argument(
        "--feedback-gain", type=float, default=12.0, help="feedback gain K [1/s] (default: %(default)s)"
    )
    parser.add_argument("--estimator", default=d.estimator, help='"one" or "two" (default: %(default)s)')
    parser.add_argument(
        "--weighting", help='wdls: "wrist" (default) or "singular_direction" (any arm); dls: "none" (default)'
    )
    parser.add_argument("--no-gain-shaping", action="store_true", help="keep the feedback on in the singular region")


def _add_out_options(parser, default: str, docs_help: str | None = None) -> None:
    parser.add_argument(
        "--out", metavar="DIR", help=f"output directory, written whole (default: {default}, replaced on each run)"
    )
    parser.add_argument("--force", action="store_true", help="replace an existing non-empty --out directory whole")
    if docs_help:
        parser.add_argument("--docs", metavar="DIR", help=docs_help)


def _add_study_options(parser) -> None:
    from irb_drake.montecarlo.cli_options import add_study_spec_options

    add_study_spec_options(parser)
    _add_out_options(parser, "runs/study", "also refresh DIR/study.md and DIR/figures/study_*.png (e.g. docs)")
    parser.add_argument("--resume", action="store_true", help="run only the chunks missing from --out's study")
    parser.add_argument("--workers", type=int, help="start a local Dask cluster of this many worker processes")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="use an existing Dask scheduler")
    parser.add_argument(
        "--connect-timeout", type=float, default=DEFAULT_CONNECT_TIMEOUT_S, metavar="S",
        help="give up on --scheduler after this long (default: %(default)s s)",
    )  # fmt: skip
    parser.add_argument(
        "--wait-for-workers", type=float, default=DEFAULT_WAIT_FOR_WORKERS_S, metavar="S",
        help="give up on a --scheduler that has no worker after this long (default: %(default)s s)",
    )  # fmt: skip
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on standard error")


def _add_meshcat_options(parser, port: bool) -> None:
    parser.add_argument(
        "--host",
        default=DEFAULT_MESHCAT_HOST,
        help="address the Meshcat server listens on (default: %(default)s, this machine only; '*' is every interface)",
    )
    if port:
        parser.add_argument(
            "--port",
            type=int,
            default=DEFAULT_MESHCAT_PORT,
            help="Meshcat's port; one that is taken is an error (default: %(default)s)",
        )


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="irb-drake",
        description="Damped least-squares inverse kinematics of the ABB IRb 2000 (Chiaverini et al. 1994) in Drake.",
    )
    parser.add_argument("--version", action="version", version=f"irb-drake {tool_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    run = sub.add_parser("run", help="simulate one case study and write summary.json and log.npz")
    run.add_argument("case", metavar="CASE", help="built-in case name (traj1-dls, ..., traj2-b) or a TOML case file")
    _add_out_options(run, "runs/<case name>")
    run.set_defaults(func=_cmd_run)
    rep = sub.add_parser("reproduce", help="run the paper's case studies; write figures, logs and report.md")
    _add_out_options(rep, "runs/reproduce", "also refresh DIR/results.md and DIR/figures (e.g. docs)")
    rep.set_defaults(func=_cmd_reproduce)
    dia = sub.add_parser("diagram", help="draw the case-study Diagram (Graphviz .dot and .svg)")
    _add_out_options(dia, "runs/diagram", "also refresh the drawings in DIR (e.g. diagrams)")
    dia.set_defaults(func=_cmd_diagram)
    ani = sub.add_parser("animate", help="replay a case in Meshcat and save a self-contained HTML page")
    ani.add_argument("case", metavar="CASE", help="built-in case name or a TOML case file")
    ani.add_argument("--out", metavar="FILE.html", required=True, help="the HTML file to write (replaced if it exists)")
    _add_meshcat_options(ani, port=False)
    ani.set_defaults(func=_cmd_animate)
    tel = sub.add_parser("teleop", help="drive the arm live in Meshcat with end-effector velocity sliders")
    _add_ik_options(tel)
    tel.add_argument("--q0", type=float, nargs="+", metavar="Q", help="start joint angles [rad], one per joint")
    tel.add_argument("--case", metavar="FILE", help="the arm and start of a TOML case file (its [robot] table)")
    tel.add_argument("--model", metavar="FILE", help="another arm's URDF or SDF (with --frame)")
    tel.add_argument("--frame", metavar="NAME", help="--model's end-effector frame")
    tel.add_argument("--base", metavar="NAME", help="--model's base frame (default: the parent of its first joint)")
    tel.add_argument("--package", metavar="NAME=FOLDER", action="append", help="a package:// folder of --model")
    tel.add_argument("--duration", type=float, help="stop after this many simulated seconds (default: run until Quit)")
    _add_meshcat_options(tel, port=True)
    tel.set_defaults(func=_cmd_teleop)
    com = sub.add_parser("compare", help="every singularity-handling scheme on Trajectories 1 and 2")
    _add_out_options(com, "runs/compare", "also refresh DIR/comparison.md and DIR/figures (e.g. docs)")
    com.set_defaults(func=_cmd_compare)
    ben = sub.add_parser("bench", help="per-cycle cost vs Drake's differential IK, real-time factor, batch engine")
    ben.add_argument("--json", metavar="FILE", help="also write the measurements as JSON")
    ben.add_argument("--markdown", metavar="FILE", help="write the report, e.g. docs/benchmarks.md")
    ben.add_argument(
        "--no-start-times",
        action="store_true",
        help="skip the start-time runs (new processes; about 10 s of the bench)",
    )
    ben.set_defaults(func=_cmd_bench)
    swp = sub.add_parser("sweep", help="scan epsilon, lambda_max, w_min on Trajectory 1 with the batch engine")
    _add_out_options(swp, "runs/sweep", "also refresh DIR/figures/sweep_traj1.{csv,png} (e.g. docs)")
    for name in ("epsilon", "lambda_max", "w_min"):
        swp.add_argument(f"--{name.replace('_', '-')}", dest=name, metavar="START:STOP:COUNT", help=f"grid of {name}")
    swp.set_defaults(func=_cmd_sweep)
    sty = sub.add_parser("study", help="Monte Carlo study through the singularities, on Dask; Parquet and study.md")
    _add_study_options(sty)
    sty.set_defaults(func=_cmd_study)
    srp = sub.add_parser("study-report", help="make a study's study.md and figures again from its files alone")
    srp.add_argument("dir", metavar="DIR", help="the study folder")
    srp.set_defaults(func=_cmd_study_report)
    svf = sub.add_parser("study-verify", help="check every file of a study against its ledger, chunks.jsonl")
    svf.add_argument("dir", metavar="DIR", help="the study folder")
    svf.set_defaults(func=_cmd_study_verify)
    scl = sub.add_parser("study-scale", help="the study's runs/s in process and on local Dask workers")
    from irb_drake.montecarlo.cli_options import DEFAULT_CLUSTER_NODES, add_study_spec_options

    add_study_spec_options(scl)
    scl.add_argument(
        "--cluster-nodes", type=int, default=DEFAULT_CLUSTER_NODES,
        help="machines like this one in the projected cluster (default: %(default)s)",
    )  # fmt: skip
    scl.add_argument("--repeats", type=int, default=3, help="times each place runs the study (default: %(default)s)")
    scl.add_argument(
        "--report-runs",
        type=int,
        default=10**6,
        help="runs of the replicated dataset whose report's memory is measured (default: %(default)s)",
    )
    scl.add_argument("--markdown", metavar="FILE", help="write the report, e.g. docs/study_scale.md")
    scl.set_defaults(func=_cmd_study_scale)
    fit = sub.add_parser("fit", help="search the reconstructed table and the servo against the paper's quantities")
    _add_out_options(fit, "runs/fit", "also refresh DIR/reconstruction_fit.md and its figure (e.g. docs)")
    fit.set_defaults(func=_cmd_fit)
    sok = sub.add_parser("soak", help="long teleoperation run through the singularities, with checks")
    sok.add_argument("--cycles", type=int, default=100_000, help="control periods to run (default: %(default)s)")
    sok.add_argument("--seed", type=int, default=0, help="seed of the simulated operator, >= 0 (default: %(default)s)")
    sok.add_argument("--markdown", metavar="FILE", help="write the report, e.g. docs/robustness.md")
    sok.set_defaults(func=_cmd_soak)
    return parser


def _quiet_broken_pipe() -> int:
    """The reader of standard output went away (``| head``): end without a traceback."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    return EXIT_BROKEN_PIPE


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    with interrupts.handled():
        code = _main(argv)
        if interrupts.received() is not None and code not in (EXIT_INTERRUPTED, EXIT_TERMINATED):
            # a signal that a library caught and logged: the command did not publish (outputs checks), and stops
            code = _interrupted(interrupts.received())
    return code


def _interrupted(signum: int | None) -> int:
    if signum == signal.SIGTERM:
        print("error: terminated: stopped by SIGTERM", file=sys.stderr)
        return EXIT_TERMINATED
    print("error: interrupted: stopped by Ctrl-C", file=sys.stderr)
    return EXIT_INTERRUPTED


def _main(argv: list[str] | None) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        args.command_line = shlex.join(["irb-drake", *(sys.argv[1:] if argv is None else argv)])
        if args.command is None:
            parser.print_help(sys.stderr)
            return EXIT_INPUT_ERROR
        return args.func(args)
    except InputError as err:
        if interrupts.received() is not None:  # a signal swallowed, then an error of the half-done work
            return _interrupted(interrupts.received())
        print(f"error: {err}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    except KeyboardInterrupt:
        return _interrupted(signal.SIGINT)
    except interrupts.Terminated:
        return _interrupted(signal.SIGTERM)
    except BrokenPipeError:
        return _quiet_broken_pipe()
    except OSError as err:
        if interrupts.received() is not None:
            return _interrupted(interrupts.received())
        where = quote(err.filename) if err.filename else "output"
        print(f"error: {where}: {err.strerror or err}", file=sys.stderr)
        return EXIT_FAILED


def run() -> None:
    """The ``irb-drake`` program: :func:`main`, then the exit, during which libraries shut down (a local Dask
    cluster's processes): a further Ctrl-C is ignored there, and SIGTERM ends it at once with code 143, so that
    neither prints a traceback."""
    code = main()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, lambda signum, frame: os._exit(EXIT_TERMINATED))
    sys.exit(code)


if __name__ == "__main__":
    run()
