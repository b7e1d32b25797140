"""How a study's chunks are run: failures reported for what they are, the terminal's lines kept apart."""

from __future__ import annotations

import io
import signal
import subprocess
import sys
import time

from irb_drake.montecarlo import execution
from tests.io.test_outputs import tiny_file_system


def test_a_full_disk_under_local_workers_is_the_io_error_not_a_lost_scheduler(tmp_path):
    with tiny_file_system(tmp_path / "disk", "64k") as disk:
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "irb_drake.cli",
                "study",
                "--runs",
                "100",
                "--workers",
                "2",
                "--no-progress",
                "--out",
                str(disk / "study"),
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert list(disk.iterdir()) == []
    lines = proc.stderr.splitlines()
    assert proc.returncode == 1, proc.stderr[-3000:]
    assert len(lines) == 1 and "No space left on device" in lines[0] and "scheduler" not in lines[0], lines


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_line_is_ended_when_a_study_stops_short(monkeypatch):
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    bar = execution._Progress(100, True)
    bar.advance(40)
    bar.close()
    print("error: something", file=sys.stderr)
    assert terminal.getvalue().splitlines()[-1] == "error: something"
    assert terminal.getvalue().count("\n") == 2


def test_ctrl_c_three_times_in_a_study_on_local_workers_is_one_line_and_130(tmp_path):
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "irb_drake.cli",
            "study",
            "--runs",
            "1000",
            "--chunk-size",
            "25",
            "--workers",
            "2",
            "--out",
            str(tmp_path / "study"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        first = proc.stderr.readline()  # the first tenth of the runs is done: the workers are at work
        assert first.startswith("study ["), first
        for _ in range(3):
            proc.send_signal(signal.SIGINT)
            time.sleep(0.3)  # the later ones land in the clean-up and in the exit
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert err.splitlines() == ["error: interrupted: stopped by Ctrl-C"], err
