"""Ctrl-C and SIGTERM, held until the command has stopped: a signal that a library swallowed still stops it.

Python runs a signal's handler between two of its own steps, and the handler raises (``KeyboardInterrupt``,
:class:`Terminated`), so that partial outputs are removed on the way out.  When that step is Python code called
back from C++ (Drake logs through Python's ``logging``), the C++ side catches the exception, prints it and carries
on.  So the handler records the signal; inside a ``logging`` call it raises nothing and sends the signal again
:data:`RESEND_S` later, when the call has returned.  And :func:`check` raises a recorded signal again: every
output is published through :mod:`irb_drake.io.outputs`, which calls it before each rename into place, so
nothing is published after a signal, and the command line exits with the signal's code however the exception
travelled.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
from collections.abc import Iterator

#: How long after a signal that arrived inside a ``logging`` call it is sent again [s].
RESEND_S = 0.02


class Terminated(BaseException):
    """SIGTERM, raised as an exception so that partial outputs are cleaned up on the way out."""


#: The first signal received while :func:`handled` is in force, or None.
_received: int | None = None
#: Within :func:`deferred`: a signal is recorded, not raised.
_deferring = False


def received() -> int | None:
    """The signal (``signal.SIGINT`` or ``signal.SIGTERM``) this command received, or None."""
    return _received


def _raise(signum: int) -> None:
    if signum == signal.SIGTERM:
        raise Terminated
    raise KeyboardInterrupt


def _in_logging(frame) -> bool:
    while frame is not None:
        if frame.f_code.co_filename == logging.__file__:
            return True
        frame = frame.f_back
    return False


def _on_signal(signum, frame) -> None:
    global _received
    if _received is None:
        _received = signum
    if _deferring:
        return
    if _in_logging(frame):  # perhaps called back from C++, which would swallow the exception: again, later
        timer = threading.Timer(RESEND_S, os.kill, (os.getpid(), signum))
        timer.daemon = True
        timer.start()
        return
    _raise(signum)


def check() -> None:
    """Raise the signal received, if any (again, where the first exception was swallowed), in the main thread,
    where the command runs; other threads (an in-process study's chunks under way, which finish and are recorded
    after a Ctrl-C) go on; nothing within a :func:`deferred` block, the clean-up after the first."""
    if _received is not None and not _deferring and threading.current_thread() is threading.main_thread():
        _raise(_received)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Within the block (a clean-up after a first Ctrl-C, say), a signal is recorded but raises nothing, so that
    the clean-up finishes; :func:`check` raises it after."""
    global _deferring
    before, _deferring = _deferring, True
    try:
        yield
    finally:
        _deferring = before


@contextlib.contextmanager
def handled() -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM raise and are recorded (in the main thread; elsewhere nothing
    changes).  The record is cleared when the block ends."""
    global _received
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, _on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    _received = None
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        _received = None
