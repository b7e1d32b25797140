"""The study's Parquet dataset: its files and their metadata (the schemas are in :mod:`.dataset_schema`, the manifest
that names the study in :mod:`.manifest`, the provenance in :mod:`.provenance`).

``DIR/results.parquet`` is a Hive-partitioned dataset, one folder per scheme:
``scheme=NAME/GGGGGG/chunk-NNNNNN.parquet``, a file per chunk and scheme, at most
:data:`CHUNKS_PER_FOLDER` files per folder (``GGGGGG`` is the chunk's index over it): a row per run and
scheme.  ``DIR/runs.parquet/GGGGGG/chunk-NNNNNN.parquet`` holds what each run is, once whatever the schemes
(its start, its line and its singular configuration: :data:`RUNS_SCHEMA`), joined to the results by
``run``.  Each file is
written by whoever ran the chunk (a Dask worker, or this process), beside its place and renamed into it, so a
file present is complete; a chunk is complete when its runs file and all its schemes' files are there
(:meth:`StudySpec.chunk_files`).  Each dataset's ``_common_metadata`` holds its whole schema and the provenance;
``DIR/chunks.jsonl`` records, a line per chunk, the files each task reported (path, rows, SHA-256): the ledger
(:mod:`.ledger`, with ``DIR/executions.json``).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import socket
from collections.abc import Iterator
from fnmatch import fnmatchcase
from pathlib import Path

import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from irb_drake.errors import InputError, first_line, quote
from irb_drake.io.outputs import temporary_pattern, write_file
from irb_drake.montecarlo.dataset_schema import (
    BARE_FILE_SCHEMA,
    BARE_RUNS_SCHEMA,
    COMMON_SCHEMA,
    PARTITION,
    RUNS_SCHEMA,
    SCHEMA,
    ChunkTables,
    sorted_rows,
)
from irb_drake.montecarlo.manifest import StudyGone, read_manifest, read_study_id
from irb_drake.montecarlo.provenance import provenance
from irb_drake.montecarlo.study_spec import SCHEMA_VERSION, StudySpec

DATASET_DIR = "results.parquet"

#: The runs' own table: a file per chunk.
RUNS_DIR = "runs.parquet"

#: Chunk files in one folder at most.
CHUNKS_PER_FOLDER = 1000

COMMON_METADATA = "_common_metadata"


#: The key of the provenance in the Parquet files' key-value metadata.
METADATA_KEY = "irb_drake.study"


#: A chunk's file name, and the names :func:`irb_drake.io.outputs.write_file` writes it under first.
_CHUNK_FILE = re.compile(r"^chunk-(\d{6,})\.parquet$")

_CHUNK_TEMPORARY = temporary_pattern("chunk-*.parquet")

_COMMON_METADATA_TEMPORARY = temporary_pattern(COMMON_METADATA)

_SCHEME_FOLDER = re.compile(rf"^{PARTITION}=([A-Za-z0-9_.-]+)$")

_GROUP_FOLDER = re.compile(r"^\d{6}$")

#: The dataset's files, as patterns under the study folder (what a study folder may hold).
DATASET_FILES = (
    f"{DATASET_DIR}/{COMMON_METADATA}",
    f"{DATASET_DIR}/{PARTITION}=*/[0-9]*/chunk-*.parquet",
    f"{RUNS_DIR}/{COMMON_METADATA}",
    f"{RUNS_DIR}/[0-9]*/chunk-*.parquet",
)


def _in_group(folder: Path, chunk: int) -> Path:
    return folder / f"{chunk // CHUNKS_PER_FOLDER:06d}" / f"chunk-{chunk:06d}.parquet"


def chunk_path(out_dir: Path, chunk: int, scheme: str) -> Path:
    """Where chunk ``chunk``'s rows of ``scheme`` are."""
    return _in_group(Path(out_dir) / DATASET_DIR / f"{PARTITION}={scheme}", chunk)


def runs_path(out_dir: Path, chunk: int) -> Path:
    """Where chunk ``chunk``'s runs are."""
    return _in_group(Path(out_dir) / RUNS_DIR, chunk)


def _chunks_in_groups(folder: Path) -> Iterator[tuple[int, Path]]:
    """(chunk, path) of every chunk file in the group folders (``GGGGGG``) of ``folder``."""
    if not folder.is_dir():
        return
    for group in folder.iterdir():
        if _GROUP_FOLDER.fullmatch(group.name) and group.is_dir():
            for path in group.iterdir():
                if (m := _CHUNK_FILE.fullmatch(path.name)) and path.is_file():
                    yield int(m.group(1)), path


def _chunk_files_present(out_dir: Path) -> Iterator[tuple[str, int, Path]]:
    """(scheme, chunk, path) of every chunk file in the dataset."""
    root = Path(out_dir) / DATASET_DIR
    if not root.is_dir():
        return
    for scheme_dir in root.iterdir():
        match = _SCHEME_FOLDER.fullmatch(scheme_dir.name)
        if match is not None and scheme_dir.is_dir():
            for chunk, path in _chunks_in_groups(scheme_dir):
                yield match.group(1), chunk, path


def dataset_chunk_files(out_dir: Path) -> list[Path]:
    """Every chunk file in both tables of the dataset, results and runs, in a sorted list."""
    files = [path for _, _, path in _chunk_files_present(out_dir)]
    files += [path for _, path in _chunks_in_groups(Path(out_dir) / RUNS_DIR)]
    return sorted(files)


def completed_chunks(out_dir: Path, spec: StudySpec | None = None) -> set[int]:
    """The chunks whose every file is in the dataset (each file is complete: it was renamed in whole).  Without
    ``spec``, the study of ``out_dir``'s manifest."""
    if not (Path(out_dir) / DATASET_DIR).is_dir():
        return set()
    spec = read_manifest(out_dir) if spec is None else spec
    present: dict[int, set[str]] = {}
    for scheme, chunk, _ in _chunk_files_present(out_dir):
        present.setdefault(chunk, set()).add(scheme)
    with_runs = {chunk for chunk, _ in _chunks_in_groups(Path(out_dir) / RUNS_DIR)}
    return {
        c
        for c, schemes in present.items()
        if c < spec.chunks and c in with_runs and schemes >= set(spec.chunk_files(c))
    }


def pending_chunks(spec: StudySpec, done: set[int]) -> Iterator[int]:
    """The chunks of ``spec`` not in ``done``, in order, one at a time (a study may have 10^10 of them)."""
    return (chunk for chunk in range(spec.chunks) if chunk not in done)


def _chunk_problem(path: Path, rows: int, expected: pa.Schema) -> str | None:
    """What is wrong with a chunk's file, or None where it is a chunk file of ``expected``'s columns (as written,
    :data:`BARE_FILE_SCHEMA` or :data:`BARE_RUNS_SCHEMA`) with ``rows`` rows."""
    try:
        metadata = pq.read_metadata(path)
        schema = metadata.schema.to_arrow_schema()
    except (OSError, pa.ArrowException) as err:
        return f"cannot be read ({first_line(err)})"
    if not schema.remove_metadata().equals(expected):
        return "has another schema"
    if metadata.num_rows != rows:
        return f"has {metadata.num_rows} rows, not {rows}"
    return None


def check_dataset(out_dir: Path, spec: StudySpec) -> list[str]:
    """Make ``out_dir``'s dataset exactly chunks of ``spec`` before a resume; return what was done, a line each.

    Temporary files of an interrupted write are removed; a chunk file that
    cannot be read, or whose schema or row count is wrong, is removed so that
    it is computed again.  Any other file is refused (an :class:`InputError`):
    the dataset is the study, and nothing else.
    """
    notes, temporaries = [], 0
    for root, scheme_folders in ((Path(out_dir) / DATASET_DIR, True), (Path(out_dir) / RUNS_DIR, False)):
        if not root.is_dir():
            continue

        def refuse(relative: str, root: Path = root) -> InputError:
            return InputError(
                "--resume", f"{quote(str(root))} holds {quote(relative)}, which is not a file of this study: remove it"
            )

        depth = 3 if scheme_folders else 2  # [scheme=NAME/]GGGGGG/chunk-NNNNNN.parquet
        for path in sorted(root.rglob("*")):
            relative = path.relative_to(root).as_posix()
            parts = relative.split("/")
            if path.is_symlink():
                raise refuse(relative)
            if path.is_dir():
                groups = parts[1:] if scheme_folders else parts
                if not (
                    (not scheme_folders or _SCHEME_FOLDER.fullmatch(parts[0]))
                    and len(groups) <= 1
                    and all(_GROUP_FOLDER.fullmatch(g) for g in groups)
                ):
                    raise refuse(relative + "/")
                continue
            if relative == COMMON_METADATA:
                continue
            folder = _SCHEME_FOLDER.fullmatch(parts[0]) if scheme_folders and len(parts) == 3 else None
            in_place = len(parts) == depth and (folder is not None or not scheme_folders)
            match = _CHUNK_FILE.fullmatch(parts[-1])
            chunk = int(match.group(1)) if match else None
            files = spec.chunk_files(chunk) if chunk is not None and chunk < spec.chunks else {}
            if fnmatchcase(relative, _COMMON_METADATA_TEMPORARY):  # rewritten when the study runs on
                path.unlink()
                notes.append(f"note: removed an unfinished {COMMON_METADATA} of an interrupted run")
                continue
            if in_place and fnmatchcase(parts[-1], _CHUNK_TEMPORARY):
                path.unlink()
                temporaries += 1
                continue
            if folder is not None and folder.group(1) in files and path == chunk_path(out_dir, chunk, folder.group(1)):
                problem = _chunk_problem(path, files[folder.group(1)], BARE_FILE_SCHEMA)
            elif not scheme_folders and files and path == runs_path(out_dir, chunk):
                problem = _chunk_problem(path, spec.chunk_runs(chunk), BARE_RUNS_SCHEMA)
            else:
                raise refuse(relative)
            if problem is not None:
                path.unlink()
                notes.append(f"note: {root.name}/{relative} {problem}: it is run again")
    if temporaries:
        plural = "s" * (temporaries > 1)
        notes.append(f"note: removed {temporaries} unfinished chunk file{plural} of an interrupted run")
    return notes


def file_metadata(spec: StudySpec, made_by: dict, chunk: int | None = None) -> dict[bytes, bytes]:
    """The Parquet key-value metadata of the dataset's files: the study, its provenance (and the chunk)."""
    record = {"schema_version": SCHEMA_VERSION, "study": spec.to_json(), "provenance": made_by}
    if chunk is not None:
        record["chunk"] = chunk
    return {METADATA_KEY.encode(): json.dumps(record, sort_keys=True).encode()}


def write_common_metadata(out_dir: Path, spec: StudySpec, made_by: dict) -> list[Path]:
    """Each table's ``_common_metadata``: its whole schema (the results' with the partition key) and the
    provenance."""
    written = []
    for folder, whole in ((DATASET_DIR, COMMON_SCHEMA), (RUNS_DIR, RUNS_SCHEMA)):
        path = Path(out_dir) / folder / COMMON_METADATA
        path.parent.mkdir(parents=True, exist_ok=True)
        schema = whole.with_metadata(file_metadata(spec, made_by))
        written.append(write_file(path, lambda target, schema=schema: pq.write_metadata(schema, target)))
    return written


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes, read a MiB at a time."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _make_folders_below(root: Path, folder: Path) -> None:
    """``folder`` and its parents up to the existing ``root``; never ``root`` itself (gone: :class:`StudyGone`)."""
    missing = []
    while folder != root and not folder.is_dir():
        missing.append(folder)
        folder = folder.parent
    try:
        for level in reversed(missing):
            level.mkdir(exist_ok=True)
    except FileNotFoundError:
        raise StudyGone(root) from None


def file_record(out_dir: Path, path: Path, rows: int) -> dict:
    """A chunk file's record in the ledger: its path relative to ``out_dir``, its rows and its SHA-256."""
    return {"path": path.relative_to(out_dir).as_posix(), "rows": rows, "sha256": file_sha256(path)}


def write_chunk(out_dir: Path, spec: StudySpec, chunk: int, tables: ChunkTables, study_id: str) -> list[dict]:
    """Write one chunk's tables into the dataset, its runs and a file per scheme, each beside its place first, with
    the provenance of this process (and its host and process id, ``written_by``); what was written: a
    ``{"path", "rows", "sha256"}`` per file, the path relative to ``out_dir``.

    Each file is renamed into place only while ``out_dir`` holds the study ``study_id``
    (:func:`read_study_id`), and no folder above the dataset's is made: a chunk that finishes after its study was
    removed or replaced raises :class:`StudyGone` and leaves nothing."""

    def still_this_study() -> None:
        if read_study_id(out_dir) != study_id:
            raise StudyGone(Path(out_dir))

    metadata = file_metadata(spec, {**provenance(), "written_by": f"{socket.gethostname()}:{os.getpid()}"}, chunk)
    schemes = tables.results[PARTITION].to_pylist()
    parts = [(runs_path(out_dir, chunk), tables.runs.cast(BARE_RUNS_SCHEMA))]
    for scheme in spec.chunk_files(chunk):
        rows = tables.results.filter(pa.array([s == scheme for s in schemes])).drop_columns([PARTITION])
        parts.append((chunk_path(out_dir, chunk, scheme), rows.cast(BARE_FILE_SCHEMA)))
    written = []
    still_this_study()
    for path, table in parts:
        _make_folders_below(Path(out_dir), path.parent)
        contents = table.replace_schema_metadata(metadata)
        write_file(
            path, lambda target, contents=contents: pq.write_table(contents, target), before_rename=still_this_study
        )
        written.append(file_record(out_dir, path, table.num_rows))
    return written


def dataset_files(out_dir: Path, spec: StudySpec | None = None) -> list[Path]:
    """The chunk files of the dataset: with ``spec``, exactly its chunks' (a missing one is a FileNotFoundError)."""
    if spec is None:
        return sorted(path for _, _, path in _chunk_files_present(out_dir))
    return _all_present([chunk_path(out_dir, c, scheme) for c in range(spec.chunks) for scheme in spec.chunk_files(c)])


def _all_present(files: list[Path]) -> list[Path]:
    """``files``, each of which must be there (a missing one is a FileNotFoundError)."""
    for path in files:
        if not path.is_file():
            raise FileNotFoundError(f"the study's file {path} is missing")
    return files


def read_results(out_dir: Path, spec: StudySpec | None = None) -> pa.Table:
    """The dataset in memory, sorted by run, engine and scheme (the same table whatever order the chunks were
    written in): for tests and small studies; the report reads the files with duckdb instead.

    With ``spec``, exactly its chunks are read (a missing one is an error); without, the chunk files present.
    """
    files = [str(p) for p in dataset_files(out_dir, spec)]
    if not files:
        return SCHEMA.empty_table()
    partitioning = ds.partitioning(pa.schema([(PARTITION, pa.string())]), flavor="hive")
    root = str(Path(out_dir) / DATASET_DIR)
    table = ds.dataset(files, format="parquet", partitioning=partitioning, partition_base_dir=root).to_table()
    return sorted_rows(table)


def read_runs(out_dir: Path, spec: StudySpec | None = None) -> pa.Table:
    """The runs table in memory, sorted by run (:data:`RUNS_SCHEMA`): with ``spec``, exactly its chunks' (a missing
    file is a FileNotFoundError); without, the files present."""
    if spec is None:
        files = [path for _, path in sorted(_chunks_in_groups(Path(out_dir) / RUNS_DIR))]
    else:
        files = _all_present([runs_path(out_dir, c) for c in range(spec.chunks)])
    if not files:
        return RUNS_SCHEMA.empty_table()
    table = pa.concat_tables([pq.read_table(path) for path in files])
    return table.cast(RUNS_SCHEMA).sort_by([("run", "ascending")])
