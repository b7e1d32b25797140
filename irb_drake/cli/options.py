"""The options the commands share, and how they become settings and output places."""

from __future__ import annotations

import argparse
from pathlib import Path

from irb_drake.errors import InputError
from irb_drake.io.outputs import (
    OutputDir,
    check_docs_dir,
    check_output_dir,
)
from irb_drake.io.servers import (
    DEFAULT_CONNECT_TIMEOUT_S,
    DEFAULT_MESHCAT_HOST,
    DEFAULT_MESHCAT_PORT,
    DEFAULT_WAIT_FOR_WORKERS_S,
)


class Parser(argparse.ArgumentParser):
    """argparse, but usage errors are one line in the project's error format."""

    def error(self, message: str):
        raise InputError("arguments", message)


def output_dir(args, default: Path) -> OutputDir:
    """The command's ``--out`` directory, checked; an output of the tool's at the default place is replaced whole."""
    if args.out is None:
        return check_output_dir("--out", default, owned=True, command=args.command_line)
    return check_output_dir("--out", args.out, force=args.force, command=args.command_line)


def docs_dir(args) -> Path | None:
    return check_docs_dir("--docs", args.docs) if args.docs else None


def ik_parameters(args):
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


def add_ik_options(parser) -> None:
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


def add_out_options(parser, default: str, docs_help: str | None = None) -> None:
    parser.add_argument(
        "--out", metavar="DIR", help=f"output directory, written whole (default: {default}, replaced on each run)"
    )
    parser.add_argument("--force", action="store_true", help="replace an existing non-empty --out directory whole")
    if docs_help:
        parser.add_argument("--docs", metavar="DIR", help=docs_help)


def add_study_options(parser) -> None:
    from irb_drake.montecarlo.cli_options import add_study_spec_options

    add_study_spec_options(parser)
    add_out_options(parser, "runs/study", "also refresh DIR/study.md and DIR/figures/study_*.png (e.g. docs)")
    parser.add_argument("--resume", action="store_true", help="run only the chunks missing from --out's study")
    parser.add_argument("--workers", type=int, help="start a local Dask cluster of this many worker processes")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="use an existing Dask scheduler")
    parser.add_argument(
        "--connect-timeout",
        type=float,
        default=DEFAULT_CONNECT_TIMEOUT_S,
        metavar="S",
        help="give up on --scheduler after this long (default: %(default)s s)",
    )
    parser.add_argument(
        "--wait-for-workers",
        type=float,
        default=DEFAULT_WAIT_FOR_WORKERS_S,
        metavar="S",
        help="give up on a --scheduler that has no worker after this long (default: %(default)s s)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on standard error")


def add_meshcat_options(parser, port: bool) -> None:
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
