"""A study on a real ``dask scheduler`` refuses, before its first chunk, workers it cannot trust."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import irb_drake
from tests.conftest import free_port

#: Dask processes: seconds each.
pytestmark = pytest.mark.slow

_DASK = [sys.executable, "-m", "distributed.cli.dask_scheduler"]


@contextlib.contextmanager
def _scheduler():
    port = free_port()
    proc = subprocess.Popen(
        [*_DASK, "--host", "127.0.0.1", "--port", str(port), "--dashboard-address", "127.0.0.1:0"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        yield f"tcp://127.0.0.1:{port}"
    finally:
        proc.kill()
        proc.wait()


def _worker_command(
    address: str,
    *,
    prefix: tuple[str, ...] = (),
    python: tuple[str, ...] = ("-m", "distributed.cli.dask_worker"),
    nanny: bool = False,
) -> list[str]:
    """A ``dask worker`` of one process and one thread on loopback, started by ``prefix`` (a command that wraps
    it) with ``python``'s arguments."""
    return [
        *prefix,
        sys.executable,
        *python,
        address,
        *(("--nworkers", "1") if nanny else ("--no-nanny",)),
        "--nthreads",
        "1",
        "--no-dashboard",
        "--host",
        "127.0.0.1",
    ]


def _study_with_one_worker(out: Path, command, **popen) -> subprocess.CompletedProcess:
    """A study on a new scheduler that has one worker, started by ``command(address)``."""
    from distributed import Client

    with _scheduler() as address:
        worker = subprocess.Popen(command(address), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, **popen)
        try:
            with Client(address, timeout="30s") as client:
                client.wait_for_workers(1, timeout=60)
            return _study(address, out)
        finally:
            worker.kill()
            worker.wait()


def _study(address: str, out: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "irb_drake.cli",
            "study",
            "--runs",
            "8",
            "--chunk-size",
            "4",
            "--diagram-every",
            "0",
            "--no-progress",
            "--scheduler",
            address,
            "--out",
            str(out),
            *extra,
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )


def _one_line(proc: subprocess.CompletedProcess, code: int, start: str) -> str:
    lines = [line for line in proc.stderr.splitlines() if not line.startswith("study: waiting")]
    assert proc.returncode == code, proc.stderr[-3000:]
    assert len(lines) == 1 and lines[0].startswith(start), proc.stderr[-3000:]
    return lines[0]


def test_a_worker_that_runs_other_code_of_the_same_version_is_refused_before_any_chunk(tmp_path):
    copy = tmp_path / "other" / "irb_drake"
    shutil.copytree(Path(irb_drake.__file__).parent, copy, ignore=shutil.ignore_patterns("*.c", "__pycache__"))
    source = copy / "montecarlo" / "trajectories.py"  # the same version, other lines: 1 % longer
    source.write_text(source.read_text() + "\nHALF_LENGTH_M = tuple(1.01 * x for x in HALF_LENGTH_M)\n")
    environment = {**os.environ, "PYTHONPATH": str(copy.parent)}
    proc = _study_with_one_worker(tmp_path / "s", _worker_command, env=environment, cwd=str(copy.parent))
    line = _one_line(proc, 2, "error: --scheduler: the worker ")
    assert "runs irb-drake" in line and "install the same build everywhere" in line
    assert not (tmp_path / "s").exists()


def test_a_worker_without_the_package_is_one_line_and_exit_2(tmp_path):
    hide = (
        "-c",
        "import sys; sys.modules['irb_drake'] = None; from distributed.cli.dask_worker import main; "
        "sys.argv[0] = 'dask worker'; main()",
    )
    proc = _study_with_one_worker(tmp_path / "s", lambda a: _worker_command(a, python=hide, nanny=False))
    line = _one_line(proc, 2, "error: --scheduler: a worker at ")
    assert "cannot run irb-drake" in line
    assert not (tmp_path / "s").exists()


def test_a_scheduler_without_workers_is_waited_on_as_said_then_given_up(tmp_path):
    with _scheduler() as address:
        start = time.monotonic()
        proc = _study(address, tmp_path / "s", "--wait-for-workers", "2")
        waited = time.monotonic() - start
    assert proc.stderr.splitlines()[0].startswith(f"study: waiting up to 2 s for a worker to join {address}")
    _one_line(proc, 2, "error: --wait-for-workers: no worker joined ")
    assert waited >= 2.0
    assert not (tmp_path / "s").exists()


def test_a_worker_that_does_not_see_the_study_folder_is_refused_before_any_chunk(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    if subprocess.run(["unshare", "--mount", "true"], capture_output=True).returncode != 0:
        pytest.skip("cannot make a mount namespace here")
    # the worker's own mount namespace, where the folder is another (empty) file system
    prefix = (
        "unshare",
        "--mount",
        "--propagation",
        "private",
        "sh",
        "-c",
        f'mount -t tmpfs tmpfs "{shared}" && exec "$0" "$@"',
    )
    proc = _study_with_one_worker(shared / "s", lambda a: _worker_command(a, prefix=prefix))
    line = _one_line(proc, 2, "error: --out: the worker ")
    assert "does not share the study folder" in line
    assert not (shared / "s").exists()


def test_a_chunk_in_flight_when_the_client_stops_never_makes_the_removed_study_again(tmp_path):
    out = tmp_path / "s"
    with _scheduler() as address:
        worker = subprocess.Popen(_worker_command(address), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            from distributed import Client

            with Client(address, timeout="30s") as client:
                client.wait_for_workers(1, timeout=60)
            client_proc = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "irb_drake.cli",
                    "study",
                    "--runs",
                    "900",
                    "--chunk-size",
                    "300",
                    "--diagram-every",
                    "0",
                    "--no-progress",
                    "--scheduler",
                    address,
                    "--out",
                    str(out),
                ],
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
            while not (out / "study.json").exists() and client_proc.poll() is None:
                time.sleep(0.05)
            time.sleep(1.0)  # the chunks are on the worker, which takes seconds for each
            client_proc.send_signal(signal.SIGINT)
            _, err = client_proc.communicate(timeout=120)
            assert client_proc.returncode == 130, err
            removed = not out.exists()  # no chunk had finished: the new study was removed whole
            deadline = time.monotonic() + 6  # twice what the worker takes for a chunk of 300 runs
            while time.monotonic() < deadline:
                time.sleep(0.5)
                if removed:
                    assert not out.exists(), sorted(p.name for p in out.iterdir())
        finally:
            worker.kill()
            worker.wait()
    if not removed:  # a chunk had finished: what --resume does first makes the ledger cover what is there
        from irb_drake.montecarlo.ledger import reconcile_ledger
        from irb_drake.montecarlo.manifest import read_manifest

        reconcile_ledger(out, read_manifest(out))
        ledger = [json.loads(line)["chunk"] for line in (out / "chunks.jsonl").read_text().splitlines()]
        assert ledger == sorted(completed(out))


def completed(out: Path) -> set[int]:
    from irb_drake.montecarlo.dataset import completed_chunks

    return completed_chunks(out) if (out / "study.json").exists() else set()
