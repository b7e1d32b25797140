"""Running a study's chunks: in this process, on a local Dask cluster, or on an existing one.

* In process (the default) the chunks run one after another here.
* ``workers=N`` starts a ``distributed.LocalCluster`` of N worker processes
  on 127.0.0.1 (its HTTP server too, on a free port), one thread each; they
  ignore Ctrl-C, which the client handles by closing the cluster.
* ``scheduler="tcp://HOST:PORT"`` sends the chunks to a running Dask
  scheduler, whose workers must have this package installed.

Whatever the place, each chunk is :func:`.chunk.run_chunk` of (spec, index);
the main process writes each finished chunk into the dataset as it arrives,
so an interrupted study keeps every finished chunk and ``--resume`` runs only
the others.  A worker lost mid-chunk is replaced by Dask and its chunk run
again elsewhere, with the same result.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import CancelledError, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from distributed.diagnostics.plugin import WorkerPlugin

from irb_drake.errors import InputError, quote
from irb_drake.io.servers import DEFAULT_CONNECT_TIMEOUT_S
from irb_drake.montecarlo.chunk import run_chunk
from irb_drake.montecarlo.dataset import StudySpec, completed_chunks, pending_chunks, write_chunk

_ADDRESS = re.compile(r"^tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.-]+):(\d{1,5})$")


def check_scheduler_address(text: str) -> str:
    """A Dask scheduler address ``tcp://HOST:PORT``, or an input error naming ``--scheduler``."""
    match = _ADDRESS.match(text) if isinstance(text, str) else None
    if match is None or not 1 <= int(match.group(2)) <= 65535:
        raise InputError("--scheduler", f"must be tcp://HOST:PORT with a port in 1..65535, got {quote(text)}")
    return text


@dataclass
class ExecutionReport:
    where: str
    """``"in process"``, ``"LocalCluster of N workers"`` or the scheduler's address."""
    chunks_run: int
    runs_run: int
    wall_s: float
    """From the first chunk sent to the last one written [s]."""
    startup_s: float = 0.0
    """Starting the local cluster or connecting to the scheduler, before that [s]."""

    @property
    def runs_per_s(self) -> float:
        return self.runs_run / self.wall_s if self.wall_s > 0 else 0.0


class _Progress:
    """A one-line progress bar on standard error: runs done and runs/s (a line per 10% when not a terminal)."""

    def __init__(self, total_runs: int, enabled: bool):
        self.total, self.done, self.enabled = total_runs, 0, enabled
        self.start = time.perf_counter()
        self.tty = sys.stderr.isatty()
        self._next_decile = 1

    def advance(self, runs: int) -> None:
        self.done += runs
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        rate = self.done / elapsed if elapsed > 0 else 0.0
        width = 30
        filled = int(width * self.done / self.total) if self.total else width
        line = f"study [{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} runs, {rate:.0f} runs/s"
        if self.tty:
            print("\r" + line, end="" if self.done < self.total else "\n", file=sys.stderr, flush=True)
        elif self.done * 10 >= self._next_decile * self.total:
            print(line, file=sys.stderr, flush=True)
            self._next_decile = self.done * 10 // self.total + 1


def _chunk_task(spec: StudySpec, chunk: int, threads: int | None):
    if threads is not None:  # the compiled engine's threads in this worker (irb_drake.compiled.engine_threads)
        os.environ["OMP_NUM_THREADS"] = str(threads)
    return run_chunk(spec, chunk)


_DASK_LOGGERS = ("distributed", "tornado", "bokeh")


def _quiet_dask() -> None:
    """Dask's own log messages off in this process (:class:`_QuietWorker` in the workers).

    Dask's logging config gives some children their own level (``distributed.client``: WARNING,
    ``tornado.application``: ERROR), so they do not follow their parent's: each configured logger under
    these names is set too.  Without that, a Ctrl-C that lands while the client waits on a result makes
    ``distributed.utils.sync``'s cancel callback log a traceback (a NameError in Dask's own code, whose
    future is not yet assigned) and the client warn that it reschedules a key.
    """
    names = set(_DASK_LOGGERS) | {
        name for name in logging.root.manager.loggerDict if name.split(".")[0] in _DASK_LOGGERS
    }
    for name in names:
        logging.getLogger(name).setLevel(logging.CRITICAL)


class _QuietWorker(WorkerPlugin):
    """A worker plugin: Ctrl-C reaches a terminal's whole process group, but only the client handles it
    (and closes the cluster), and the workers' log messages stay off the terminal; workers that Dask
    restarts get the plugin again."""

    name = "irb-drake-quiet-worker"

    def setup(self, worker):
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        _quiet_dask()


def _start_local_cluster(workers: int):
    """A LocalCluster on 127.0.0.1 whose worker processes ignore SIGINT from the start: they inherit the ignored
    signal while they are spawned."""
    from distributed import LocalCluster

    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if in_main else None
    try:
        return LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
        )  # fmt: skip
    finally:
        if in_main:
            signal.signal(signal.SIGINT, previous)


class SchedulerLost(Exception):
    """The connection to the Dask scheduler broke while chunks were under way: finished chunks are kept."""


async def _identify(scheduler: str, timeout_s: float) -> dict:
    """The scheduler's answer to Dask's ``identity`` call, the whole exchange within ``timeout_s``."""
    from distributed.comm import connect

    async def exchange():
        comm = await connect(scheduler, timeout=timeout_s)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    return await asyncio.wait_for(exchange(), timeout_s)


def _connect(scheduler: str, timeout_s: float):
    """A client of the Dask scheduler at ``scheduler``.

    Dask's own ``Client(timeout=...)`` bounds the TCP connection but not the handshake after it, so a
    listener that is not a Dask scheduler (an HTTP server, a silent port) would hold it forever: the whole
    exchange is tried first, with the deadline on all of it.
    """
    from distributed import Client

    try:
        with ThreadPoolExecutor(1) as probe:  # a loop of its own, even where the caller's thread runs one
            identity = probe.submit(asyncio.run, _identify(scheduler, timeout_s)).result()
        if not isinstance(identity, dict) or identity.get("type") != "Scheduler":
            raise OSError(f"it answered, but not as a Dask scheduler: {str(identity)[:40]}")
        return Client(scheduler, timeout=f"{timeout_s}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as err:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError("--scheduler", f"no Dask scheduler answered at {quote(scheduler)} within {timeout_s:g} s "
                         f"({quote(reason)})") from None  # fmt: skip


#: Chunks submitted ahead of those finished, per worker thread: enough to keep every worker busy, while the
#: client's memory does not grow with the number of chunks.
_IN_FLIGHT_PER_THREAD = 4


def run_chunks(
    spec: StudySpec,
    out_dir: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S,
    progress: bool = True,
    on_chunk: Callable[[int, object], None] | None = None,
) -> ExecutionReport:
    """Run the chunks of ``spec`` not yet in ``out_dir``'s dataset and write each one as it finishes.

    ``on_chunk(chunk, client)`` is called after each chunk is written (``client`` is None in process).
    """
    done = {c for c in completed_chunks(out_dir) if c < spec.chunks}
    total_runs = spec.runs - sum(spec.chunk_runs(c) for c in done)
    total_chunks = spec.chunks - len(done)
    start = time.perf_counter()

    written: list[int] = []

    def finished(chunk: int, table, client) -> None:
        write_chunk(out_dir, chunk, table)
        written.append(chunk)
        bar.advance(spec.chunk_runs(chunk))
        if on_chunk is not None:
            on_chunk(chunk, client)

    if workers is None and scheduler is None:
        bar = _Progress(total_runs, progress)
        for chunk in pending_chunks(spec, done):
            finished(chunk, run_chunk(spec, chunk), None)
        return ExecutionReport("in process", len(written), bar.done, time.perf_counter() - start)

    from distributed import Client, as_completed

    _quiet_dask()
    cluster = None
    if scheduler is None:
        cluster = _start_local_cluster(workers)
        client = Client(cluster, set_as_default=False)
        client.register_plugin(_QuietWorker())
        threads = max(1, (os.cpu_count() or 1) // max(1, workers or 1))
        where = f"LocalCluster of {workers} worker{'s' * (workers != 1)}"
    else:
        client = _connect(scheduler, connect_timeout_s)
        threads, where = None, scheduler
    startup_s = time.perf_counter() - start
    bar = _Progress(total_runs, progress)
    start = time.perf_counter()
    identity = spec.identity()  # task keys: two studies on one scheduler never share a result
    pending = pending_chunks(spec, done)
    futures: dict = {}

    @contextlib.contextmanager
    def scheduler_calls():
        """A broken connection to the scheduler, in what is inside, as :class:`SchedulerLost` (writing a chunk
        is outside: a full disk stays the command line's I/O error)."""
        try:
            yield
        except (CancelledError, OSError) as err:
            raise SchedulerLost(
                f"lost the Dask scheduler at {quote(where)} after {len(written)} of {total_chunks} chunks "
                f"({type(err).__name__}); the finished chunks are kept: the same command with --resume runs the rest"
            ) from None

    def top_up() -> list:
        """Submit chunks until as many are in flight as the workers that are there now can take."""
        window = _IN_FLIGHT_PER_THREAD * max(1, sum(client.nthreads().values()))  # workers may join later
        submitted = []
        while len(futures) < window and (chunk := next(pending, None)) is not None:
            future = client.submit(_chunk_task, spec, chunk, threads, key=f"irb-drake-study-{identity}-{chunk}")
            futures[future] = chunk
            submitted.append(future)
        return submitted

    try:
        with scheduler_calls():
            queue = as_completed(top_up(), loop=client.loop)
        for future in queue:
            with scheduler_calls():
                table = future.result()
                future.release()
            finished(futures.pop(future), table, client)
            with scheduler_calls():
                queue.update(top_up())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return ExecutionReport(where, len(written), bar.done, time.perf_counter() - start, startup_s)
