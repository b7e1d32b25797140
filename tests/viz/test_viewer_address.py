"""The viewer's address: an empty host is refused, the address is printed as a browser takes it, and every
interface but loopback is warned of.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

from irb_drake.cli import main


def _teleop(host: str) -> subprocess.Popen:
    from tests.conftest import free_port

    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "irb_drake.cli",
            "teleop",
            "--duration",
            "30",
            "--host",
            host,
            "--port",
            str(free_port()),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_an_empty_host_is_refused(capsys):
    assert main(["teleop", "--host", "", "--duration", "0.1"]) == 2
    assert capsys.readouterr().err.startswith("error: --host: must not be empty")


@pytest.mark.parametrize(("host", "url"), [("::1", "http://[::1]:"), ("0.0.0.0", "http://localhost:")])
def test_the_viewers_address_is_printed_right_and_every_interface_is_warned_of(host, url):
    proc = _teleop(host)
    try:
        line = ""
        deadline = time.monotonic() + 60
        while not line.startswith("teleop: open") and time.monotonic() < deadline and proc.poll() is None:
            line = proc.stdout.readline()
        assert url in line, (line, proc.poll())
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    warned = [x for x in err.splitlines() if x.startswith("warning: --host:")]
    assert len(warned) == (host != "::1"), err
    assert all("no authentication" in x for x in warned)
