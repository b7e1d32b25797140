"""The ``irb-drake`` command line.

Bad input exits with code 2 and one line ``error: <field>: <what is wrong>``
on standard error, before any file is written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .validation import InputError


class _Parser(argparse.ArgumentParser):
    """argparse, but usage errors are one line in the project's error format."""

    def error(self, message: str):
        raise InputError("arguments", message)


def _format_joint_values(values, fmt: str = "{:.2f}") -> str:
    return "  ".join(f"{j + 1}: {fmt.format(v)}" for j, v in enumerate(values))


def _format_intervals(intervals) -> str:
    if not intervals:
        return "none"
    return ", ".join(f"joint {j} {a:.3f}-{b:.3f} s" for j, a, b in intervals)


def print_summary(summary: dict, wall_time_s: float) -> None:
    """A short human summary of one run."""
    s = summary
    print(
        f"{s['case']}: {s['steps']} steps of {s['period_s'] * 1e3:g} ms "
        f"({s['final_time_s']:g} s simulated in {wall_time_s:.2f} s wall time)"
    )
    print(
        f"  final error: translation {s['final_translation_error_m']:.4f} m, "
        f"orientation {s['final_orientation_error_rad']:.4f} rad"
    )
    print(f"  peak joint speed [rad/s]: {_format_joint_values(s['peak_joint_speed_rad_s'])}")
    print(f"  speed saturation: {_format_intervals(s['saturation_intervals_s'])}")
    if s["range_limit_intervals_s"]:
        print(f"  joint range limits: {_format_intervals(s['range_limit_intervals_s'])}")
    if s["target_reached"]:
        print("  target: reached")
    else:
        why = "" if s["target_reachable"] else f" (out of reach: {s['target_unreachable_reason']})"
        print(
            f"  target not reached: {s['final_translation_error_m']:.4f} m and "
            f"{s['final_orientation_error_rad']:.4f} rad from the final pose{why}"
        )
    for a, b, names in s["fault_intervals_s"]:
        print(f"  FAULT {a:.3f}-{b:.3f} s: {', '.join(names)} (zero increments commanded)")
    crossings = ", ".join(f"{t:.3f} s" for t in s["sigma_crossings_s"]) or "none"
    print(
        f"  smallest sigma6 {s['min_sigma6']:.4f} at {s['time_of_min_sigma6_s']:.3f} s; "
        f"estimate crossings: {crossings}; largest sigma6 estimate error {s['max_sigma6_estimate_error']:.2e}"
    )


def _cmd_run(args) -> int:
    from .cases import load_case
    from .results_io import write_run
    from .simulation import run_case

    case = load_case(args.case)
    out_dir = Path(args.out) if args.out else Path("runs") / case.name
    result = run_case(case)
    files = write_run(result, out_dir)
    print_summary(result.summary, result.wall_time_s)
    print("  wrote " + ", ".join(str(f) for f in files))
    return 0


def _cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    reproduce(Path(args.out), Path(args.docs) if args.docs else None)
    return 0


def _cmd_diagram(args) -> int:
    from .drawing import write_diagrams

    files, hint = write_diagrams(Path(args.out))
    print("wrote " + ", ".join(str(f) for f in files))
    if hint:
        print(hint)
    return 0


def _cmd_animate(args) -> int:
    from .animation import animate_case, write_animation
    from .cases import load_case

    case = load_case(args.case)
    out = Path(args.out)
    if out.suffix.lower() not in (".html", ".htm"):
        raise InputError("--out", f"must be an .html file, got {args.out!r}")
    animation = animate_case(case)
    write_animation(animation, out)
    print(
        f"wrote {out}: {case.name} replayed in Meshcat ({animation.result.summary['steps']} steps); "
        f"open it in a browser (add #t=0.5 to the address to pause at 0.5 s)"
    )
    return 0


def _cmd_compare(args) -> int:
    from .bench import machine_description
    from .compare import comparison_markdown, plot_comparison, run_comparison
    from .results_io import text_writer, write_files_atomically

    results = run_comparison()
    m = machine_description()
    out = Path(args.out)
    figures = {
        f"comparison_{title.lower().replace(' ', '')}.png": (lambda t, r: lambda p: plot_comparison(t, r, p))(
            title, runs
        )
        for title, runs in results.items()
    }
    files = write_files_atomically(out / "figures", figures)
    markdown = comparison_markdown(results, f"{m['cpu']} ({m['cores']} cores)")
    files += write_files_atomically(out, {"comparison.md": text_writer(markdown)})
    print("wrote " + ", ".join(str(f) for f in files))
    return 0


def _cmd_bench(args) -> int:
    from .bench import run_benchmarks, write_benchmarks

    results = run_benchmarks()
    files = write_benchmarks(
        results, Path(args.markdown) if args.markdown else None, Path(args.json) if args.json else None
    )
    c = results["cycle"]
    print(
        "per cycle (median): "
        + ", ".join(f"{name} {s['median_us']:.1f} us" for name, s in c.items())
        + f"; batch {results['batch']['runs']} runs in {results['batch']['wall_s']:.2f} s"
    )
    for name, s in results["realtime"].items():
        print(f"  {name}: {s['realtime_factor']:.0f}x real time")
    if files:
        print("wrote " + ", ".join(str(f) for f in files))
    return 0


def _cmd_sweep(args) -> int:
    from .sweep import DEFAULT_GRID, parse_grid, run_sweep, write_sweep

    grid = {name: parse_grid(getattr(args, name), name) for name in DEFAULT_GRID}
    grid = {name: DEFAULT_GRID[name] if values is None else values for name, values in grid.items()}
    points, wall = run_sweep(grid=grid)
    title = f"Trajectory 1, weighted DLS: {len(points)} runs of the batch engine in {wall:.1f} s"
    files = write_sweep(points, Path(args.out), title.split(":")[0] + f" ({len(points)} parameter sets)")
    best = min(points, key=lambda p: p.final_translation_error_m if p.peak_speed_fraction_of_limit < 0.999 else 1e9)
    print(
        f"{title}; most accurate without saturation: epsilon {best.epsilon:g}, lambda_max {best.lambda_max:g}, "
        f"w_min {best.w_min:g}: {best.final_translation_error_m:.4f} m at {best.peak_joint_speed_rad_s:.2f} rad/s"
    )
    print("wrote " + ", ".join(str(f) for f in files))
    return 0


def _cmd_soak(args) -> int:
    from .results_io import text_writer, write_files_atomically
    from .soak import run_soak, soak_markdown, soak_passed
    from .validation import check_number

    cycles = int(check_number("--cycles", args.cycles, minimum=1, maximum=10_000_000))
    report = run_soak(cycles, seed=args.seed)
    failed = soak_passed(report.figures)
    for name, value in report.figures.items():
        print(f"  {name}: {value}")
    if args.markdown:
        path = Path(args.markdown)
        write_files_atomically(path.parent, {path.name: text_writer(soak_markdown(report, args.seed))})
        print(f"wrote {path}")
    print("soak passed" if not failed else "soak FAILED: " + "; ".join(failed))
    return 0 if not failed else 1


def _ik_parameters(args):
    """IKParameters from the command-line options; errors name the option (``--w-min``)."""
    from .parameters import IKParameters

    try:
        return IKParameters(
            scheme=args.scheme,
            epsilon=args.epsilon,
            lambda_max=args.lambda_max,
            w_min=args.w_min,
            feedback_gain=args.feedback_gain,
            estimator=args.estimator,
            gain_shaping=not args.no_gain_shaping,
        )
    except InputError as err:
        raise InputError("--" + err.field.removeprefix("ik.").replace("_", "-"), err.message) from None


def _cmd_teleop(args) -> int:
    from .teleop import DEFAULT_Q0, run_teleop
    from .validation import check_joint_positions, check_number

    params = _ik_parameters(args)
    q0 = check_joint_positions("--q0", args.q0) if args.q0 is not None else DEFAULT_Q0
    duration = None
    if args.duration is not None:
        duration = check_number("--duration", args.duration, minimum=0.0, exclusive_minimum=True, unit="s")
    run_teleop(params, q0, duration_s=duration)
    return 0


def _add_ik_options(parser) -> None:
    from .parameters import IKParameters

    d = IKParameters()
    parser.add_argument("--scheme", default="wdls", help='"dls" or "wdls" (default: %(default)s)')
    parser.add_argument("--epsilon", type=float, default=d.epsilon, help="singular region size (default: %(default)s)")
    parser.add_argument("--lambda-max", type=float, default=d.lambda_max, help="largest damping (default: %(default)s)")
    parser.add_argument("--w-min", type=float, default=d.w_min, help="smallest wrist weight (default: %(default)s)")
    parser.add_argument(
        "--feedback-gain", type=float, default=12.0, help="feedback gain K [1/s] (default: %(default)s)"
    )
    parser.add_argument("--estimator", default=d.estimator, help='"one" or "two" (default: %(default)s)')
    parser.add_argument("--no-gain-shaping", action="store_true", help="keep the feedback on in the singular region")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="irb-drake",
        description="Damped least-squares inverse kinematics of the ABB IRb 2000 (Chiaverini et al. 1994) in Drake.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="simulate one case study and write summary.json and log.npz")
    run.add_argument("case", metavar="CASE", help="built-in case name (traj1-dls, ..., traj2-b) or a TOML case file")
    run.add_argument("--out", metavar="DIR", help="output directory (default: runs/<case name>)")
    run.set_defaults(func=_cmd_run)
    rep = sub.add_parser("reproduce", help="run the paper's case studies; write figures, logs and report.md")
    rep.add_argument("--out", metavar="DIR", default="runs/reproduce", help="output directory (default: %(default)s)")
    rep.add_argument("--docs", metavar="DOCS", help="also write DOCS/results.md and DOCS/figures (e.g. docs)")
    rep.set_defaults(func=_cmd_reproduce)
    dia = sub.add_parser("diagram", help="draw the case-study Diagram (Graphviz .dot and .svg)")
    dia.add_argument("--out", metavar="DIR", default="diagrams", help="output directory (default: %(default)s)")
    dia.set_defaults(func=_cmd_diagram)
    ani = sub.add_parser("animate", help="replay a case in Meshcat and save a self-contained HTML page")
    ani.add_argument("case", metavar="CASE", help="built-in case name or a TOML case file")
    ani.add_argument("--out", metavar="FILE.html", required=True, help="the HTML file to write")
    ani.set_defaults(func=_cmd_animate)
    tel = sub.add_parser("teleop", help="drive the arm live in Meshcat with end-effector velocity sliders")
    _add_ik_options(tel)
    tel.add_argument("--q0", type=float, nargs=6, metavar="Q", help="start joint angles [rad], joints 1..6")
    tel.add_argument("--duration", type=float, help="stop after this many simulated seconds (default: run until Quit)")
    tel.set_defaults(func=_cmd_teleop)
    com = sub.add_parser("compare", help="every singularity-handling scheme on Trajectories 1 and 2")
    com.add_argument(
        "--out", metavar="DIR", default="docs", help="writes DIR/comparison.md and DIR/figures (default: %(default)s)"
    )
    com.set_defaults(func=_cmd_compare)
    ben = sub.add_parser("bench", help="per-cycle cost vs Drake's differential IK, real-time factor, batch engine")
    ben.add_argument("--json", metavar="FILE", help="also write the measurements as JSON")
    ben.add_argument("--markdown", metavar="FILE", help="write the report, e.g. docs/benchmarks.md")
    ben.set_defaults(func=_cmd_bench)
    swp = sub.add_parser("sweep", help="scan epsilon, lambda_max, w_min on Trajectory 1 with the batch engine")
    swp.add_argument("--out", metavar="DIR", default="docs/figures", help="output directory (default: %(default)s)")
    for name in ("epsilon", "lambda_max", "w_min"):
        swp.add_argument(f"--{name.replace('_', '-')}", dest=name, metavar="START:STOP:COUNT", help=f"grid of {name}")
    swp.set_defaults(func=_cmd_sweep)
    sok = sub.add_parser("soak", help="long teleoperation run through the singularities, with checks")
    sok.add_argument("--cycles", type=int, default=100_000, help="control periods to run (default: %(default)s)")
    sok.add_argument("--seed", type=int, default=0, help="seed of the simulated operator (default: %(default)s)")
    sok.add_argument("--markdown", metavar="FILE", help="write the report, e.g. docs/robustness.md")
    sok.set_defaults(func=_cmd_soak)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except InputError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
