"""A signal stops a command with its code, even when it arrives inside a call that a library swallows."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap

import pytest

#: A program that sends itself ``SIG`` while Drake logs (its Meshcat says where it listens), then runs a command.
_SIGNAL_WHILE_DRAKE_LOGS = textwrap.dedent(
    """
    import logging, os, signal, sys
    from irb_drake.cli import main

    class SignalWhileLogging(logging.Handler):
        def emit(self, record):
            if "Meshcat" in record.getMessage():
                os.kill(os.getpid(), int(sys.argv[1]))

    logger = logging.getLogger("drake")
    logger.addHandler(SignalWhileLogging())
    logger.setLevel(logging.INFO)
    logging.Logger.setLevel = lambda self, level: None  # the handler sees Drake's every record
    sys.exit(main(["animate", "traj1-dls", "--out", sys.argv[2]]))
    """
)


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_inside_a_drake_log_call_stops_the_command_and_publishes_nothing(tmp_path, sig, code):
    out = tmp_path / "a.html"
    proc = subprocess.run(
        [sys.executable, "-c", _SIGNAL_WHILE_DRAKE_LOGS, str(int(sig)), str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == code, proc.stderr
    own = [line for line in proc.stderr.splitlines() if not line.startswith("INFO:drake:")]  # the test's logging
    word, name = ("terminated", "SIGTERM") if sig == signal.SIGTERM else ("interrupted", "Ctrl-C")
    assert own == [f"error: {word}: stopped by {name}"], proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_recorded_signal_stops_the_main_thread_only():
    import threading

    from irb_drake import interrupts

    with interrupts.handled():
        interrupts._received = signal.SIGINT  # as the handler records it
        outcome = []
        worker = threading.Thread(target=lambda: outcome.append(interrupts.check()))
        worker.start()
        worker.join()
        assert outcome == [None]  # a chunk under way in a thread finishes and is written
        with pytest.raises(KeyboardInterrupt):
            interrupts.check()
    assert interrupts.received() is None
