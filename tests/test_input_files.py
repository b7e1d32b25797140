"""A user's input file is read only when it is a regular file under its limit, and never waited on."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from irb_drake.errors import InputError
from irb_drake.input_files import read_input_file


def _run(*args: str) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(
            [sys.executable, "-m", "irb_drake.cli", *args], capture_output=True, text=True, timeout=90
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"irb-drake {' '.join(args)} waited on its input")


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (("study", "--robot", "{fifo}", "--runs", "1", "--out", "{out}"), "--robot"),
        (("teleop", "--case", "{fifo}"), "case"),
    ],
)
def test_a_fifo_given_as_an_input_file_is_refused_without_waiting(tmp_path, args, field):
    fifo = tmp_path / "input.toml"
    os.mkfifo(fifo)
    proc = _run(*(a.format(fifo=fifo, out=tmp_path / "out") for a in args))
    lines = proc.stderr.splitlines()
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert len(lines) == 1 and lines[0].startswith(f"error: {field}: ") and "not a regular file" in lines[0], lines


def test_a_device_is_refused_without_being_read():
    with pytest.raises(InputError, match=r"^case: '/dev/zero' is not a regular file$"):
        read_input_file("case", "/dev/zero", 1 << 20)


def test_a_file_over_the_limit_is_refused_and_one_at_it_is_read(tmp_path):
    (tmp_path / "f").write_bytes(b"x" * 100)
    assert read_input_file("case", tmp_path / "f", 100) == b"x" * 100
    with pytest.raises(InputError, match="has 100 bytes: larger than the limit of 99 bytes"):
        read_input_file("case", tmp_path / "f", 99)


def test_a_long_path_is_echoed_with_the_files_own_name(tmp_path):
    deep = tmp_path / ("d" * 80)
    deep.mkdir()
    with pytest.raises(InputError, match=r"no-such-case\.toml'"):
        read_input_file("case", deep / "no-such-case.toml", 100)
