"""Studies on a Dask scheduler: two studies keep their own results, a lost scheduler is one line and ``--resume``
continues, a listener that is not Dask is given up on within the connect timeout.
"""

from __future__ import annotations

import socket
import threading
import time
from http.server import HTTPServer, SimpleHTTPRequestHandler

import pytest

import irb_drake.montecarlo.execution
import irb_drake.sim.simulation
from irb_drake.cli import main
from irb_drake.montecarlo.dataset import completed_chunks, read_results

#: Dask processes: seconds each.
pytestmark = pytest.mark.slow

STUDY = ["study", "--runs", "6", "--chunk-size", "2", "--diagram-every", "0", "--no-progress"]


@pytest.fixture(scope="module")
def scheduler():
    """A Dask scheduler on the loopback address with one worker thread, in this process."""
    from distributed import LocalCluster

    cluster = LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp://",
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    )
    yield cluster
    cluster.close()


def test_two_studies_with_one_seed_on_one_scheduler_keep_their_own_results(tmp_path, capsys, scheduler, monkeypatch):
    address = scheduler.scheduler_address
    options = [
        "study",
        "--runs",
        "4",
        "--chunk-size",
        "2",
        "--diagram-every",
        "0",
        "--no-progress",
        "--scheduler",
        address,
        "--seed",
        "3",
    ]
    ran = []
    real = irb_drake.montecarlo.execution.record_chunk

    def second_study_while_the_first_holds_its_results(out_dir, chunk, files):
        if not ran:  # the first study's first chunk: its futures are still held on the scheduler
            ran.append(None)
            ran[0] = main([*options, "--epsilon", "0.08", "--out", str(tmp_path / "b")])
        return real(out_dir, chunk, files)

    monkeypatch.setattr(irb_drake.montecarlo.execution, "record_chunk", second_study_while_the_first_holds_its_results)
    assert main([*options, "--epsilon", "0.04", "--out", str(tmp_path / "a")]) == 0
    assert ran == [0]
    assert set(read_results(tmp_path / "a")["epsilon"].to_pylist()) == {0.04}
    assert set(read_results(tmp_path / "b")["epsilon"].to_pylist()) == {0.08}


def test_a_scheduler_lost_mid_study_is_one_line_with_its_exit_code_and_resume_continues(tmp_path, capsys, monkeypatch):
    from distributed import LocalCluster

    cluster = LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp://",
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    )
    out = tmp_path / "s"
    real = irb_drake.montecarlo.execution.record_chunk

    def lose_the_scheduler_after_the_first_chunk(out_dir, chunk, files):
        real(out_dir, chunk, files)
        if len(completed_chunks(out_dir)) == 1:
            cluster.close()

    monkeypatch.setattr(irb_drake.montecarlo.execution, "record_chunk", lose_the_scheduler_after_the_first_chunk)
    options = ["study", "--runs", "40", "--chunk-size", "2", "--diagram-every", "0", "--no-progress"]
    # the client gives up on the closed scheduler after --connect-timeout: a short one keeps the test short
    code = main([*options, "--scheduler", cluster.scheduler_address, "--connect-timeout", "1", "--out", str(out)])
    err = capsys.readouterr().err.splitlines()
    assert code == 3 and len(err) == 1, err
    assert err[0].startswith("error: --scheduler: lost the Dask scheduler at ") and "--resume" in err[0], err
    assert len(completed_chunks(out)) >= 1
    monkeypatch.undo()
    assert main([*options, "--out", str(out), "--resume"]) == 0
    assert len(completed_chunks(out)) == 20


class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


class _Silent(threading.Thread):
    """A TCP listener on the loopback address that accepts and never answers."""

    def __init__(self):
        super().__init__(daemon=True)
        self.socket = socket.create_server(("127.0.0.1", 0))
        self.port = self.socket.getsockname()[1]
        self.accepted = []

    def run(self):
        while True:
            try:
                self.accepted.append(self.socket.accept()[0])
            except OSError:
                return


@pytest.mark.parametrize("server", ["silent", "http"])
def test_a_listener_that_is_not_dask_gives_up_within_the_connect_timeout_and_leaves_nothing(tmp_path, capsys, server):
    if server == "silent":
        listener = _Silent()
        listener.start()
        port, stop = listener.port, listener.socket.close
    else:
        http = HTTPServer(("127.0.0.1", 0), _QuietHandler)
        threading.Thread(target=http.serve_forever, daemon=True).start()
        port, stop = http.server_address[1], http.shutdown
    try:
        start = time.monotonic()
        out = tmp_path / "s"
        args = [*STUDY, "--scheduler", f"tcp://127.0.0.1:{port}", "--connect-timeout", "1", "--out", str(out)]
        assert main(args) == 2
        elapsed = time.monotonic() - start
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1 and err[0].startswith("error: --scheduler: no Dask scheduler answered at "), err
        assert elapsed < 6 and list(tmp_path.iterdir()) == []  # a failed start leaves nothing
        assert main(args) == 2 and "exists" not in capsys.readouterr().err  # the same command is not refused
    finally:
        stop()
