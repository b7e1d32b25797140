"""The study report's own failures: a full temporary folder is the I/O error it is."""

from __future__ import annotations

import os
import subprocess
import sys

from tests.io.test_outputs import tiny_file_system


def test_a_full_temporary_folder_under_the_report_is_one_line_and_exit_1(tmp_path):
    with tiny_file_system(tmp_path / "tmp", "16k") as scratch:
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "irb_drake.cli",
                "study",
                "--runs",
                "40",
                "--no-progress",
                "--out",
                str(tmp_path / "study"),
            ],
            capture_output=True,
            text=True,
            timeout=300,
            env={**os.environ, "TMPDIR": str(scratch)},
        )
        assert list(scratch.iterdir()) == []  # the report's scratch folder is removed
    lines = proc.stderr.splitlines()
    assert proc.returncode == 1, proc.stderr[-3000:]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "No space left on device" in lines[0], lines
