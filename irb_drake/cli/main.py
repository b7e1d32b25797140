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

import contextlib
import os
import shlex
import signal
import sys

from irb_drake import interrupts
from irb_drake.cli.exit_codes import EXIT_BROKEN_PIPE, EXIT_FAILED, EXIT_INPUT_ERROR, EXIT_INTERRUPTED, EXIT_TERMINATED
from irb_drake.cli.parser import build_parser
from irb_drake.errors import InputError, quote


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
