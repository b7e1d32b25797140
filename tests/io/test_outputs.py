"""Output places: checked before any work, written whole, never mixed with an old run's, cleaned up on interrupts."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import irb_drake.bench.benchmarks
import irb_drake.sim.simulation
import irb_drake.studies.compare
import irb_drake.studies.reproduce
import irb_drake.studies.soak
import irb_drake.studies.sweep
import irb_drake.viz.drawing
import irb_drake.viz.replay
from irb_drake.cli import main
from irb_drake.io.outputs import write_tree
from tests.conftest import free_port

REPO = Path(__file__).resolve().parents[2]
TINY_SWEEP = ["--epsilon", "0.04:0.04:1", "--lambda-max", "0.04:0.04:1", "--w-min", "0.1:0.1:1"]


@pytest.fixture
def no_work(monkeypatch):
    """Every command's expensive step raises: an output check must fail before it."""

    def simulated(*args, **kwargs):
        raise AssertionError("simulated before the output places were checked")

    for module, name in [
        (irb_drake.sim.simulation, "run_case"),
        (irb_drake.studies.reproduce, "run_all"),
        (irb_drake.studies.compare, "run_comparison"),
        (irb_drake.studies.sweep, "run_sweep"),
        (irb_drake.bench.benchmarks, "run_benchmarks"),
        (irb_drake.studies.soak, "run_soak"),
        (irb_drake.viz.replay, "animate_case"),
        (irb_drake.viz.drawing, "diagram_writers"),
    ]:
        monkeypatch.setattr(module, name, simulated)


def places(tmp_path: Path) -> dict[str, Path]:
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    a_dir = tmp_path / "a_dir"
    a_dir.mkdir()
    return {
        "file where a directory is expected": a_file,
        "path under a file": a_file / "out",
        "unwritable place": Path("/proc/irb-drake-no-such-place/out"),
        "directory where a file is expected": a_dir,
    }


DIR_COMMANDS = {
    "run": ["run", "traj2-a", "--out"],
    "reproduce": ["reproduce", "--out"],
    "diagram": ["diagram", "--out"],
    "compare": ["compare", "--out"],
    "sweep": ["sweep", *TINY_SWEEP, "--out"],
}
FILE_COMMANDS = {
    "animate": (["animate", "traj2-a", "--out"], ".html"),
    "bench --json": (["bench", "--json"], ".json"),
    "bench --markdown": (["bench", "--markdown"], ".md"),
    "soak --markdown": (["soak", "--cycles", "10", "--markdown"], ".md"),
}


@pytest.mark.parametrize("command", list(DIR_COMMANDS))
@pytest.mark.parametrize("kind", ["file where a directory is expected", "path under a file", "unwritable place"])
def test_bad_output_directories_are_one_line_before_any_work(tmp_path, capsys, no_work, command, kind):
    place = places(tmp_path)[kind]
    assert main([*DIR_COMMANDS[command], str(place)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: --out: "), err


@pytest.mark.parametrize("command", list(FILE_COMMANDS))
@pytest.mark.parametrize(
    "kind", ["path under a file", "unwritable place", "directory where a file is expected", "wrong suffix"]
)
def test_bad_output_files_are_one_line_before_any_work(tmp_path, capsys, no_work, command, kind):
    args, suffix = FILE_COMMANDS[command]
    if kind == "wrong suffix":
        place = tmp_path / "out.txt"
    else:
        place = places(tmp_path)[kind]
        place = place if kind == "directory where a file is expected" else place.with_suffix(suffix)
    assert main([*args, str(place)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {args[-1]}: "), err


@pytest.mark.parametrize("command", ["reproduce", "diagram", "compare", "sweep"])
def test_a_docs_directory_must_exist(tmp_path, capsys, no_work, command):
    args = DIR_COMMANDS[command][:-1]
    assert main([*args, "--out", str(tmp_path / "o"), "--docs", str(tmp_path / "missing")]) == 2
    assert capsys.readouterr().err.startswith("error: --docs: ")


def test_run_refuses_an_earlier_output_and_force_replaces_it_whole(tmp_path, capsys):
    out = tmp_path / "out"
    write_tree(out, {"log.csv": lambda p: p.write_text("an old run's file\n")})  # an earlier output of the tool's
    assert main(["run", "traj2-a", "--out", str(out)]) == 2
    assert "exists and is not empty; --force replaces it whole" in capsys.readouterr().err
    assert main(["run", "traj2-a", "--out", str(out), "--force"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [".irb-drake", "log.npz", "run.png", "summary.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging or old copies beside it


def test_the_default_place_under_runs_is_replaced_whole(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    old = tmp_path / "runs" / "traj2-a"
    write_tree(old, {"log.csv": lambda p: p.write_text("old\n")})
    assert main(["run", "traj2-a"]) == 0
    assert sorted(p.name for p in old.iterdir()) == [".irb-drake", "log.npz", "run.png", "summary.json"]


def test_no_output_place_is_the_working_directory_or_a_repository(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "keep.txt").write_text("mine")
    assert main(["run", "traj2-a", "--out", ".", "--force"]) == 2
    assert main(["diagram", "--out", str(REPO), "--force"]) == 2
    assert (tmp_path / "keep.txt").read_text() == "mine"


def test_by_default_no_command_writes_outside_runs(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["diagram"]) == 0
    assert main(["sweep", *TINY_SWEEP]) == 0
    assert main(["compare"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs"]
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["compare", "diagram", "sweep"]


def test_docs_refresh_writes_only_its_files(tmp_path, capsys):
    docs = tmp_path / "docs"
    (docs / "figures").mkdir(parents=True)
    (docs / "other.md").write_text("kept")
    assert main(["sweep", *TINY_SWEEP, "--out", str(tmp_path / "o"), "--docs", str(docs)]) == 0
    assert (docs / "other.md").read_text() == "kept"
    assert sorted(p.name for p in (docs / "figures").iterdir()) == ["sweep_traj1.csv", "sweep_traj1.png"]


def test_a_failing_writer_leaves_neither_staging_nor_new_directories(tmp_path):
    old = tmp_path / "a" / "old"
    old.mkdir(parents=True)
    (old / "x").write_text("old")

    def fail(path):
        path.write_text("partial")
        raise OSError(28, "No space left on device", str(path))

    for target in (old, tmp_path / "new" / "deeper" / "out"):
        with pytest.raises(OSError):
            write_tree(target, {"ok.txt": lambda p: p.write_text("fine"), "sub/bad.bin": fail})
    assert (old / "x").read_text() == "old" and sorted(p.name for p in old.iterdir()) == ["x"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a"]
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["old"]


@contextlib.contextmanager
def tiny_file_system(path: Path, size: str):
    path.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {mounted.stderr.decode().strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], check=True)


def cli(*args, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "irb_drake.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def test_a_full_disk_is_one_line_and_leaves_nothing(tmp_path):
    with tiny_file_system(tmp_path / "disk", "256k") as disk:
        proc = cli("reproduce", "--out", str(disk / "out"))
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 1, err
        lines = err.splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and "No space left on device" in lines[0], err
        assert list(disk.iterdir()) == []


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupt_is_one_line_with_its_exit_code_and_leaves_nothing(tmp_path, sig, code):
    out = tmp_path / "parent" / "out"
    proc = cli("reproduce", "--out", str(out), "--force")
    first = proc.stdout.readline()  # the first case is done: the run is under way
    assert first.startswith("[1/8]"), first
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert "Traceback" not in err
    assert len(err.splitlines()) == 1 and err.startswith("error: "), err
    assert list(tmp_path.iterdir()) == []  # neither the output, nor staging, nor the parent it would have made


def test_output_into_a_closed_pipe_ends_quietly(tmp_path):
    proc = cli("run", "traj2-a", "--out", str(tmp_path / "o"))
    proc.stdout.close()  # as `| head` does once it has read enough
    err = proc.stderr.read()
    proc.wait(timeout=120)
    assert "Traceback" not in err and err == ""
    assert proc.returncode == 141
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["case"] == "traj2-a"


def test_plain_command_prints_usage_and_version_works():
    proc = cli()
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and err.startswith("usage: irb-drake") and "reproduce" in err
    proc = cli("--version")
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0 and out.startswith("irb-drake ")


def wait_for_line(proc: subprocess.Popen, prefix: str, timeout_s: float = 60.0) -> str:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if line.startswith(prefix):
            return line
        if proc.poll() is not None:
            break
    raise AssertionError(f"no line starting with {prefix!r}; stderr: {proc.stderr.read()}")


def listening_addresses(pid: int) -> set[tuple[str, int]]:
    import psutil

    return {c.laddr[:2] for c in psutil.Process(pid).net_connections(kind="inet") if c.status == psutil.CONN_LISTEN}


def test_teleop_listens_on_loopback_only_and_a_taken_port_is_an_error():
    port = free_port()
    proc = cli("teleop", "--duration", "30", "--port", str(port))
    try:
        line = wait_for_line(proc, "teleop: open")
        assert f"http://127.0.0.1:{port}" in line
        addresses = listening_addresses(proc.pid)
        assert (("127.0.0.1", port)) in addresses
        assert all(host in ("127.0.0.1", "::1") for host, _ in addresses), addresses
        second = cli("teleop", "--duration", "0.1", "--port", str(port))
        _, err = second.communicate(timeout=60)
        assert second.returncode == 2
        assert err.splitlines() == [err.strip()] and err.startswith(
            f"error: --port: port {port} on '127.0.0.1' is taken by another program"
        )
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=60)
    assert proc.returncode == 130


def test_animate_leaves_no_server_listening(tmp_path, capsys):
    before = listening_addresses(os.getpid())
    assert main(["animate", "traj2-a", "--out", str(tmp_path / "a.html")]) == 0
    assert listening_addresses(os.getpid()) == before
    assert (tmp_path / "a.html").read_text().lstrip().lower().startswith(("<!doctype html", "<html"))


def test_a_host_that_is_not_this_machines_is_one_line(capsys):
    # 192.0.2.1 is a documentation address (RFC 5737): binding to it fails here and sends nothing.
    assert main(["teleop", "--host", "192.0.2.1", "--duration", "0.1"]) == 2
    assert capsys.readouterr().err.splitlines() == [
        "error: --host: cannot listen on '192.0.2.1': Cannot assign requested address"
    ]
