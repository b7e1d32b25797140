"""``irb-drake study``: the Monte Carlo singularity study, from its output folder to its report.

A study folder holds the study and nothing else (:data:`STUDY_CONTENTS`); a new study is created whole, ``force``
replaces an old one only when the new one is complete, and ``resume`` continues only the same study: the rules
are in ``docs/architecture.md`` ("A study's folder").
"""

from __future__ import annotations

import contextlib
import datetime
import fcntl
import os
import secrets
import socket
from dataclasses import dataclass
from pathlib import Path

from irb_drake import interrupts
from irb_drake.errors import InputError, quote
from irb_drake.io.output_marker import MARKER, NOT_OURS, marker_contents, remove_tool_output, replaceable_reason
from irb_drake.io.outputs import (
    check_not_url,
    check_output_dir,
    publish_tree,
    temporary_pattern,
    write_into,
    write_tree,
)
from irb_drake.montecarlo.dask_cluster import PROBE_PATTERN
from irb_drake.montecarlo.dataset import DATASET_FILES, check_dataset, completed_chunks
from irb_drake.montecarlo.execution import ExecutionReport, run_chunks
from irb_drake.montecarlo.ledger import (
    CHUNK_RECORDS,
    EXECUTIONS,
    finish_execution,
    read_executions,
    read_ledger,
    reconcile_ledger,
    start_execution,
)
from irb_drake.montecarlo.manifest import MANIFEST, manifest_writer, read_manifest
from irb_drake.montecarlo.report import REPORT, study_writers
from irb_drake.montecarlo.study_figures import FIGURE_ECDF, FIGURE_KINDS
from irb_drake.montecarlo.study_spec import StudySpec

#: The file an invocation holds locked while it works on a study folder (it names its holder).
LOCK = ".irb-drake-lock"
_STUDY_FILES = (MANIFEST, EXECUTIONS, CHUNK_RECORDS, *DATASET_FILES, REPORT, FIGURE_ECDF, FIGURE_KINDS)
#: What a study folder may hold beside its marker (the patterns its marker lists): its files, the temporary
#: files they are written as first, which a killed run leaves behind, its lock and the workers' probe files.
STUDY_CONTENTS = (*_STUDY_FILES, *(temporary_pattern(name) for name in _STUDY_FILES), LOCK, PROBE_PATTERN)
#: The folder a study is built in beside an old output it replaces (``--force``), as a pattern.
_BESIDE = ".{name}.new-study-*"


class StudyLock:
    """One invocation at a time on a study folder: an exclusive lock (``fcntl.lockf``, which NFS carries) on its
    :data:`LOCK` file, held until :meth:`release`, or the process's end (a kill releases it too)."""

    def __init__(self, folder: Path, field: str, command: str, *, claim: bool = True):
        """Lock ``folder`` (refused in one line naming ``field`` while another holds it) and write this holder
        into the file; with ``claim`` False the file is left as it is (a check that nobody holds it)."""
        path = Path(folder) / LOCK
        self._fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.lockf(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(self._fd, 400, 0).decode("utf-8", "replace").strip() or "another process"
            os.close(self._fd)
            raise InputError(
                field, f"{quote(str(folder))} is in use by {quote(holder)}: wait for it to end, or stop it"
            ) from None
        if not claim:
            return
        started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
        holder = f"{command or 'irb-drake study'} (process {os.getpid()} on {socket.gethostname()}, since {started})"
        os.ftruncate(self._fd, 0)
        os.pwrite(self._fd, holder.encode(), 0)

    def release(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)  # closing releases the lock
            self._fd = -1


def _remove_abandoned_builds(out_dir: Path) -> None:
    """Studies built beside ``out_dir`` by a ``--force`` that was killed: removed where they hold only the tool's
    files and no invocation holds them."""
    for folder in out_dir.parent.glob(_BESIDE.format(name=out_dir.name)):
        if folder.is_symlink() or not folder.is_dir():
            continue
        try:
            lock = StudyLock(folder, "--out", "", claim=False)
        except (InputError, OSError):
            continue
        try:
            remove_tool_output(folder)
        finally:
            lock.release()


@dataclass(frozen=True)
class StudyPlace:
    """Where a study goes (:func:`prepare_out_dir`)."""

    out_dir: Path
    """Where the study is when it is complete."""
    work_dir: Path
    """Where its chunks are written meanwhile: ``out_dir``, or a folder beside it while an old output of the
    tool's at ``out_dir`` waits to be replaced."""
    new: bool
    """This invocation started the study (not ``resume``)."""
    notes: tuple[str, ...] = ()
    """What was done to the dataset before resuming, a line each."""
    lock: StudyLock | None = None
    """This invocation's hold on ``work_dir``."""


@dataclass
class StudyResult:
    out_dir: Path
    execution: ExecutionReport
    rows: int
    files: list[Path]


def prepare_out_dir(
    out_dir: Path, spec: StudySpec, *, resume: bool, force: bool, owned: bool, command: str = ""
) -> StudyPlace:
    """Check ``out_dir`` for the study, before any work; start it (marker and manifest) unless resuming.  The
    folder the work goes into is locked for this invocation (:class:`StudyLock`)."""
    out_dir = Path(out_dir)
    if resume:
        check_not_url("--out", out_dir)
        if not (out_dir / MANIFEST).is_file():
            raise InputError("--resume", f"{quote(str(out_dir))} holds no study to resume (no {MANIFEST})")
        if marker_contents(out_dir) is None:
            raise InputError(
                "--resume", f"{quote(str(out_dir))} is not an irb-drake output (no {MARKER} marker): {NOT_OURS}"
            )
        held = read_manifest(out_dir)
        if held != spec:
            changed = [name for name in spec.to_json() if spec.to_json()[name] != held.to_json()[name]]
            raise InputError("--resume", f"{quote(str(out_dir))} holds another study (its {', '.join(changed)} differ)")
        read_executions(out_dir)
        lock = StudyLock(out_dir, "--resume", command)
        try:
            notes = check_dataset(out_dir, spec)  # the dataset's folders hold its files only, or one line
            reason = replaceable_reason(out_dir)  # and the rest of the folder the tool's files only
            if reason is not None:
                raise InputError("--resume", f"{quote(str(out_dir))} is not an irb-drake output ({reason}): {NOT_OURS}")
            notes += reconcile_ledger(out_dir, spec)
        except BaseException:
            lock.release()
            raise
        return StudyPlace(out_dir, out_dir, new=False, notes=tuple(notes), lock=lock)
    place = check_output_dir("--out", out_dir, force=force, owned=owned, command=command)
    _remove_abandoned_builds(place.path)
    writers = {MANIFEST: manifest_writer(spec)}
    work_dir = place.path
    if place.path.is_dir() and any(place.path.iterdir()):  # an old output, replaced when the new one is complete
        if (place.path / LOCK).exists():  # a study another invocation may be working on
            StudyLock(place.path, "--out", command, claim=False).release()
        work_dir = place.path.parent / _BESIDE.format(name=place.path.name).replace("*", secrets.token_hex(4))
    write_tree(work_dir, writers, contents=STUDY_CONTENTS, command=command)
    return StudyPlace(place.path, work_dir, new=True, lock=StudyLock(work_dir, "--out", command))


def _abandon(place: StudyPlace) -> None:
    """After a failure: a study built beside an old one is removed (the old one stays); a new study that
    finished no chunk is removed too (a failed start leaves nothing); others are kept for ``--resume``."""
    if place.work_dir != place.out_dir or (place.new and not completed_chunks(place.work_dir)):
        remove_tool_output(place.work_dir)


def run_study(
    spec: StudySpec,
    place: StudyPlace,
    *,
    machine: dict,
    workers: int | None = None,
    scheduler: str | None = None,
    connect_timeout_s: float | None = None,
    wait_for_workers_s: float | None = None,
    docs: Path | None = None,
    progress: bool = True,
    on_chunk=None,
    command: str = "irb-drake study",
) -> StudyResult:
    """Run the chunks still missing from the study at ``place`` (from :func:`prepare_out_dir`), then the report,
    which names ``command`` as the command that made it."""
    given = {"connect_timeout_s": connect_timeout_s, "wait_for_workers_s": wait_for_workers_s}
    options = {name: value for name, value in given.items() if value is not None}
    work = place.work_dir
    index, recorded = None, 0
    try:  # from the first step: an interrupt at any point leaves no new, empty study behind
        index = start_execution(work, command, machine)
        recorded = len(read_ledger(work))
        execution = run_chunks(
            spec, work, workers=workers, scheduler=scheduler, progress=progress, on_chunk=on_chunk, **options
        )
        executions = finish_execution(work, index, "complete", execution)
        writers = study_writers(work, spec, executions, command)
        write_into(work, writers)
        if work != place.out_dir:
            publish_tree(work, place.out_dir, replace=True)
    except BaseException as err:
        with interrupts.deferred():  # the record and the clean-up finish, whatever the signal that stopped the run
            if index is not None:  # the invocation was recorded: say how it ended
                with contextlib.suppress(Exception):
                    ran = [r["chunk"] for r in read_ledger(work)[recorded:]]
                    status = "interrupted" if isinstance(err, KeyboardInterrupt | interrupts.Terminated) else "failed"
                    runs = sum(spec.chunk_runs(c) for c in ran)
                    finish_execution(work, index, status, chunks_run=len(ran), runs_run=runs)
            _abandon(place)
        raise
    finally:
        if place.lock is not None:
            place.lock.release()
    files = [place.out_dir / name for name in writers]
    if docs is not None:
        files += write_into(docs, writers)
    return StudyResult(place.out_dir, execution, sum(spec.chunk_rows(c) for c in range(spec.chunks)), files)


def open_study(out_dir: Path, field: str) -> StudySpec:
    """The study in the folder ``out_dir``, which must be the tool's (one line naming ``field`` otherwise)."""
    out_dir = Path(out_dir)
    if not (out_dir / MANIFEST).is_file():
        raise InputError(field, f"{quote(str(out_dir))} holds no study (no {MANIFEST})")
    if marker_contents(out_dir) is None:
        raise InputError(field, f"{quote(str(out_dir))} is not an irb-drake output (no {MARKER} marker)")
    try:
        return read_manifest(out_dir)
    except InputError as err:
        raise InputError(field, err.message) from None


def rebuild_report(out_dir: Path, command: str) -> list[Path]:
    """``study.md`` and its figures made again from the folder's files alone (every chunk must be in); the files
    written."""
    out_dir = Path(out_dir)
    spec = open_study(out_dir, "DIR")
    lock = StudyLock(out_dir, "DIR", command)
    try:
        missing = spec.chunks - len(completed_chunks(out_dir, spec))
        if missing:
            raise InputError(
                "DIR",
                f"{quote(str(out_dir))} lacks {missing} of its {spec.chunks} chunks: finish it "
                "with `irb-drake study ... --resume` first",
            )
        writers = study_writers(out_dir, spec, read_executions(out_dir), command)
        return write_into(out_dir, writers)
    finally:
        lock.release()


def study(
    out_dir: Path | str,
    runs: int,
    *,
    seed: int = 0,
    chunk_size: int = 250,
    diagram_every: int = 0,
    robot: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = False,
) -> StudyResult:
    """Run a study into the folder ``out_dir`` from Python, as ``irb-drake study`` does (the same checks, the same
    folder), and return what it did: read its rows with :func:`irb_drake.montecarlo.dataset.read_results` (a
    pyarrow Table), or with duckdb over ``DIR/results.parquet``.  The parameters are the command's options; the
    controller's parameters are :data:`irb_drake.montecarlo.cli_options.DEFAULT_PARAMETERS`."""
    from irb_drake.io.machine import machine_description
    from irb_drake.montecarlo.cli_options import make_study_spec

    spec = make_study_spec(runs=runs, seed=seed, chunk_size=chunk_size, diagram_every=diagram_every, robot=robot)
    command = f"irb_drake.montecarlo.study.study({str(out_dir)!r}, {runs})"
    place = prepare_out_dir(Path(out_dir), spec, resume=resume, force=force, owned=False, command=command)
    return run_study(
        spec,
        place,
        machine=machine_description(),
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        command=command,
    )
