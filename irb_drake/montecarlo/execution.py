"""Running a study's chunks: in this process, on a local Dask cluster, or on an existing one.

* In process (the default) the chunks run here, one per core side by side.
* ``workers=N`` starts a ``distributed.LocalCluster`` of N worker processes
  on 127.0.0.1 (its HTTP server too, on a free port), the cores shared among
  them, a chunk per core; they ignore Ctrl-C, which the client handles by
  closing the cluster.
* ``scheduler="tcp://HOST:PORT"`` sends the chunks to a running Dask
  scheduler, whose workers must have this package installed.

Whatever the place, each chunk is :func:`.chunk.run_chunk` of (spec, index),
and whoever runs it writes it into the dataset (:func:`.dataset.write_chunk`:
the study folder must be a path every worker sees, a shared file system) and
returns only the files' paths, row counts and checksums, which the client
records; so an interrupted study keeps every finished chunk and ``--resume``
runs only the others, and no chunk's rows travel.  A worker lost mid-chunk is
replaced by Dask and its chunk run again elsewhere, with the same result.
Workers of another version of this package are refused, in one line (:mod:`.dask_cluster`: the cluster, and
the checks before the first chunk).
"""

from __future__ import annotations

import contextlib
import math
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, CancelledError, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

from irb_drake import interrupts
from irb_drake.build import build_identity, describe
from irb_drake.compiled import engine_threads, engine_threads_here
from irb_drake.errors import InputError, quote
from irb_drake.io.servers import DEFAULT_CONNECT_TIMEOUT_S, DEFAULT_WAIT_FOR_WORKERS_S
from irb_drake.montecarlo.chunk import run_chunk
from irb_drake.montecarlo.dask_cluster import (
    BuildMismatch,
    QuietWorker,
    SchedulerLost,
    check_shared_folder,
    check_workers,
    connect_scheduler,
    quiet_dask,
    start_local_cluster,
    wait_for_workers,
)
from irb_drake.montecarlo.dataset import completed_chunks, pending_chunks, write_chunk, write_common_metadata
from irb_drake.montecarlo.ledger import record_chunk
from irb_drake.montecarlo.manifest import MANIFEST, StudyGone, read_study_id, write_manifest
from irb_drake.montecarlo.provenance import provenance
from irb_drake.montecarlo.study_spec import StudySpec


@dataclass
class ExecutionReport:
    where: str
    """``"in process"``, ``"LocalCluster of N workers of M threads"`` or the scheduler's address."""
    chunks_run: int
    runs_run: int
    wall_s: float
    """From the first chunk sent to the last one written [s]."""
    startup_s: float = 0.0
    """Starting the local cluster or connecting to the scheduler, before that [s]."""
    first_chunk_start_s: float = 0.0
    """From the end of the start to the moment the first chunk began, where it ran [s] (nan: no chunk ran)."""

    @property
    def runs_per_s(self) -> float:
        return self.runs_run / self.wall_s if self.wall_s > 0 else 0.0


class _Progress:
    """A one-line progress bar on standard error: runs done and runs/s (a line per 10% when not a terminal).
    Within a chunk run here, the runs advance as its parts finish (a scheme's share of the runs each)."""

    def __init__(self, total_runs: int, enabled: bool):
        self.total, self.done, self.enabled = total_runs, 0.0, enabled
        self.start = time.perf_counter()
        self.tty = sys.stderr.isatty()
        self._next_decile = 1
        self._line_open = False  # a terminal's line holds the bar, not yet ended

    def advance(self, runs: float) -> None:
        self.done = min(self.total, self.done + runs)
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        rate = self.done / elapsed if elapsed > 0 else 0.0
        width = 30
        filled = int(width * self.done / self.total) if self.total else width
        done = round(self.done)
        line = f"study [{'#' * filled}{'.' * (width - filled)}] {done}/{self.total} runs, {rate:.0f} runs/s"
        if self.tty:
            self._line_open = done < self.total
            print("\r" + line, end="" if self._line_open else "\n", file=sys.stderr, flush=True)
        elif self.done * 10 >= self._next_decile * self.total:
            print(line, file=sys.stderr, flush=True)
            self._next_decile = int(self.done * 10 // self.total) + 1

    def close(self) -> None:
        """End the bar's line (a study stopped short), so that an error line starts a line of its own."""
        if self._line_open:
            print(file=sys.stderr, flush=True)
            self._line_open = False


class ChunkWriteFailed(Exception):
    """A worker could not write its chunk (a full disk): the :class:`OSError` it met, carried to the client apart
    from the errors of the connection, so that the client reports the I/O error, not a lost scheduler."""

    def __init__(self, code: int | None, message: str, filename: str | None):
        super().__init__(code, message, filename)
        self.code, self.message, self.filename = code, message, filename

    def as_os_error(self) -> OSError:
        return OSError(self.code, self.message, self.filename)


def _chunk_task(spec: StudySpec, chunk: int, threads: int | None, out_dir: str, client_build: dict, study_id: str):
    """Run one chunk and write it into the study ``study_id`` at ``out_dir``; when it began (the epoch [s]) and its
    files' records (None where that study is no longer there: the chunk is discarded).  An :class:`OSError` of
    the writing comes back as :class:`ChunkWriteFailed`."""
    try:
        return _run_and_write_chunk(spec, chunk, threads, out_dir, client_build, study_id)
    except StudyGone:
        return None
    except OSError as err:
        raise ChunkWriteFailed(err.errno, err.strerror or str(err), err.filename) from None


def _run_and_write_chunk(
    spec: StudySpec, chunk: int, threads: int | None, out_dir: str, client_build: dict, study_id: str
):
    if build_identity() != client_build:
        here, client = describe(build_identity()), describe(client_build)
        raise BuildMismatch(f"a worker runs irb-drake {here}, the client {client}")
    if threads is None:  # a worker of a scheduler's: its cores shared among the worker's task threads
        from distributed import get_worker

        threads = max(1, engine_threads() // max(1, get_worker().state.nthreads))
    with engine_threads_here(threads):  # the compiled engine's threads for this chunk
        started = time.time()
        return started, write_chunk(Path(out_dir), spec, chunk, run_chunk(spec, chunk), study_id)


def _run_here(
    spec: StudySpec,
    out_dir: Path,
    pending: Iterator[int],
    count: int,
    advance: Callable[[float], None],
    finished: Callable[[int, list[dict], object], None],
    study_id: str,
) -> None:
    """Run ``count`` chunks of ``pending`` in this process and write each: as many side by side as the engine has
    threads (:func:`~irb_drake.compiled.engine_threads`), each chunk's compiled loops on its share of them.

    A chunk's Python parts (drawing its runs, tabulating its rows) hold the GIL, while the compiled loops release
    it: two chunks side by side keep two cores busy where one chunk's parallel loops would leave one idle
    between them.  When one chunk fails, or on Ctrl-C, the chunks under way finish and are recorded before the
    error goes on, so no file written goes unrecorded.
    """
    lanes = max(1, min(engine_threads(), count))
    share = max(1, engine_threads() // lanes)
    lock = threading.Lock()

    def advance_safely(runs: float) -> None:
        with lock:
            advance(runs)

    def one(chunk: int) -> list[dict]:
        with engine_threads_here(share):
            return write_chunk(out_dir, spec, chunk, run_chunk(spec, chunk, progress=advance_safely), study_id)

    if lanes == 1:
        for chunk in pending:
            finished(chunk, one(chunk), None)
        return
    running: dict[Future, int] = {}
    with ThreadPoolExecutor(lanes, thread_name_prefix="irb-drake-chunk") as pool:
        try:
            while True:
                while len(running) < lanes and (chunk := next(pending, None)) is not None:
                    running[pool.submit(one, chunk)] = chunk
                if not running:
                    return
                ready, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in sorted(ready, key=running.__getitem__):
                    finished(running.pop(future), future.result(), None)
        except BaseException:
            for future, chunk in sorted(running.items(), key=lambda item: item[1]):
                with contextlib.suppress(Exception):
                    finished(chunk, future.result(), None)
            raise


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
    worker_threads: int | None = None,
    wait_for_workers_s: float = DEFAULT_WAIT_FOR_WORKERS_S,
) -> ExecutionReport:
    """Run the chunks of ``spec`` not yet in ``out_dir``'s dataset and write each one as it finishes.

    ``on_chunk(chunk, client)`` is called after each chunk is written (``client`` is None in process).  A local
    cluster's ``workers`` run ``worker_threads`` chunks side by side each (default: this machine's cores shared
    among them), each chunk on one core.  A scheduler without workers is waited on for ``wait_for_workers_s``.
    Before the first chunk, every worker must run this build (:func:`irb_drake.build.build_identity`) and see the
    study folder (:func:`check_shared_folder`).  A folder without a manifest is made this study's first.
    """
    if not (Path(out_dir) / MANIFEST).exists():
        write_manifest(out_dir, spec)
    run = _Invocation(spec, Path(out_dir), on_chunk, read_study_id(out_dir), completed_chunks(out_dir, spec))
    start = time.perf_counter()
    write_common_metadata(out_dir, spec, provenance())
    if workers is None and scheduler is None:
        bar = _Progress(run.total_runs, progress)
        first = time.perf_counter() - start if run.total_chunks else math.nan
        try:
            _run_here(
                spec, out_dir, pending_chunks(spec, run.done), run.total_chunks, bar.advance, run.finished, run.study_id
            )
        finally:
            bar.close()
        return run.report("in process", time.perf_counter() - start, 0.0, first)
    client, cluster, threads, where = _dask_client(workers, worker_threads, scheduler, connect_timeout_s)
    try:
        if scheduler is not None:
            wait_for_workers(client, where, wait_for_workers_s)
        check_workers(client, where)
        check_shared_folder(client, where, out_dir)
    except BaseException:
        client.close()
        if cluster is not None:
            cluster.close()
        raise
    return _run_on_dask(run, client, cluster, threads, where, progress, startup_s=time.perf_counter() - start)


@dataclass
class _Invocation:
    """One invocation's share of a study: the chunks it found done, and those it has written since."""

    spec: StudySpec
    out_dir: Path
    on_chunk: Callable[[int, object], None] | None
    study_id: str
    done: set[int]
    written: list[int] = field(default_factory=list)

    @property
    def total_runs(self) -> int:
        return self.spec.runs - sum(self.spec.chunk_runs(c) for c in self.done)

    @property
    def total_chunks(self) -> int:
        return self.spec.chunks - len(self.done)

    def finished(self, chunk: int, files: list[dict], client) -> None:
        """A chunk's files are in the dataset: record them, then tell ``on_chunk``."""
        record_chunk(self.out_dir, chunk, files)
        self.written.append(chunk)
        if self.on_chunk is not None:
            self.on_chunk(chunk, client)

    def report(self, where: str, wall_s: float, startup_s: float, first_s: float) -> ExecutionReport:
        runs_run = sum(self.spec.chunk_runs(c) for c in self.written)
        return ExecutionReport(where, len(self.written), runs_run, wall_s, startup_s, first_s)


def _dask_client(workers: int | None, worker_threads: int | None, scheduler: str | None, connect_timeout_s: float):
    """A client of a new local cluster of ``workers`` (``scheduler`` None), or of the scheduler at ``scheduler``:
    ``(client, cluster or None, threads per chunk or None, where in words)``."""
    from distributed import Client

    quiet_dask()
    if scheduler is not None:
        return connect_scheduler(scheduler, connect_timeout_s), None, None, scheduler
    per_worker = worker_threads or max(1, engine_threads() // max(1, workers or 1))
    cluster = start_local_cluster(workers, per_worker)
    client = Client(cluster, set_as_default=False)
    client.register_plugin(QuietWorker())
    plural = "s" * (workers != 1), "s" * (per_worker != 1)
    return client, cluster, 1, f"LocalCluster of {workers} worker{plural[0]} of {per_worker} thread{plural[1]}"


def _run_on_dask(
    run: _Invocation, client, cluster, threads: int | None, where: str, progress: bool, startup_s: float
) -> ExecutionReport:
    """Run ``run``'s pending chunks on ``client``'s workers, a few in flight per thread, writing each as it
    finishes; close the client and ``cluster`` at the end, cancelling what is still in flight."""
    from distributed import as_completed

    spec, out_dir = run.spec, run.out_dir
    bar = _Progress(run.total_runs, progress)
    start = time.perf_counter()
    started_epoch, first_started = time.time(), math.inf
    tasks = _ChunkTasks(run, client, threads)

    @contextlib.contextmanager
    def scheduler_calls():
        """A broken connection to the scheduler, in what is inside, as :class:`SchedulerLost` (writing a chunk
        is outside: a full disk stays the command line's I/O error)."""
        try:
            yield
        except (CancelledError, OSError) as err:
            raise SchedulerLost(
                f"lost the Dask scheduler at {quote(where)} after {len(run.written)} of {run.total_chunks} chunks "
                f"({type(err).__name__}); the finished chunks are kept: the same command with --resume runs the rest"
            ) from None

    try:
        with scheduler_calls():
            queue = as_completed(tasks.top_up(), loop=client.loop)
        for future in queue:
            with scheduler_calls():
                result, failed = _chunk_result(future, where)
            if failed is not None:  # the worker's disk, not the connection: raised outside
                raise failed
            chunk = tasks.in_flight.pop(future)
            if result is None:  # the worker found another study in the folder: only this client's would be
                raise InputError(
                    "--out", f"{quote(str(out_dir))} no longer holds this study: it changed while the study ran"
                )
            began, files = result
            first_started = min(first_started, began)
            run.finished(chunk, files, client)
            bar.advance(spec.chunk_runs(chunk))
            with scheduler_calls():
                queue.update(tasks.top_up())
    finally:
        with interrupts.deferred():  # a second Ctrl-C lets the workers be shut down
            bar.close()
            if tasks.in_flight:  # stopped short: the chunks in flight are not left to run on
                with contextlib.suppress(Exception):
                    client.cancel(list(tasks.in_flight))
            client.close()
            if cluster is not None:
                cluster.close()
    first = first_started - started_epoch if run.written else math.nan
    return run.report(where, time.perf_counter() - start, startup_s, first)


class _ChunkTasks:
    """The chunk tasks of an invocation on a Dask client: those in flight (future -> chunk), topped up from the
    pending chunks as the workers finish them."""

    def __init__(self, run: _Invocation, client, threads: int | None):
        self.run, self.client, self.threads = run, client, threads
        self.pending = pending_chunks(run.spec, run.done)
        self.identity = run.spec.identity()  # task keys: two studies on one scheduler never share a result
        self.in_flight: dict = {}

    def top_up(self) -> list:
        """Submit chunks until as many are in flight as the workers that are there now can take."""
        window = _IN_FLIGHT_PER_THREAD * max(1, sum(self.client.nthreads().values()))  # workers may join later
        submitted = []
        out_dir = str(self.run.out_dir.resolve())
        while len(self.in_flight) < window and (chunk := next(self.pending, None)) is not None:
            future = self.client.submit(
                _chunk_task,
                self.run.spec,
                chunk,
                self.threads,
                out_dir,
                build_identity(),
                self.run.study_id,
                key=f"irb-drake-study-{self.identity}-{chunk}",
            )
            self.in_flight[future] = chunk
            submitted.append(future)
        return submitted


def _chunk_result(future, where: str) -> tuple[object, OSError | None]:
    """A finished chunk task's result, released from the scheduler, and the ``OSError`` of a worker's failed
    write (for the caller to raise outside its scheduler calls); a worker of another build is the user's error."""
    try:
        result, failed = future.result(), None
    except BuildMismatch as err:
        raise InputError("--scheduler", f"{err} at {quote(where)}: install the same version everywhere") from None
    except ChunkWriteFailed as err:
        result, failed = None, err.as_os_error()
    future.release()
    return result, failed
