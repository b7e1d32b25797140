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
