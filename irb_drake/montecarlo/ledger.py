"""The study's records of its work: ``DIR/chunks.jsonl``, the ledger, a line per chunk with the files its task
reported (path, rows, SHA-256), and ``DIR/executions.json``, a record per invocation, made when it starts and
completed when it ends; and the reconciliation that makes the ledger cover the dataset exactly."""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path

import pyarrow.parquet as pq

from irb_drake.errors import InputError, quote
from irb_drake.io.outputs import text_writer, write_file
from irb_drake.montecarlo.dataset import chunk_path, completed_chunks, file_record, runs_path
from irb_drake.montecarlo.provenance import now_utc
from irb_drake.montecarlo.study_spec import StudySpec

CHUNK_RECORDS = "chunks.jsonl"


EXECUTIONS = "executions.json"


def record_chunk(out_dir: Path, chunk: int, files: list[dict]) -> None:
    """Append one chunk's files, as its task reported them, to ``DIR/chunks.jsonl``."""
    with open(Path(out_dir) / CHUNK_RECORDS, "a", encoding="utf-8") as f:
        f.write(json.dumps({"chunk": chunk, "files": files}, sort_keys=True) + "\n")


def read_executions(out_dir: Path) -> list[dict]:
    """The invocations recorded in ``DIR/executions.json`` (none where it is absent)."""
    path = Path(out_dir) / EXECUTIONS
    if not path.is_file():
        return []
    try:
        records = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise InputError("--resume", f"{quote(str(path))} is not a list of executions: {err}") from None
    if not isinstance(records, list) or not all(isinstance(r, dict) for r in records):
        raise InputError("--resume", f"{quote(str(path))} is not a list of executions")
    return records


def _write_executions(out_dir: Path, records: list[dict]) -> None:
    text = json.dumps(records, indent=2, allow_nan=False) + "\n"  # strict JSON: a missing value is null
    write_file(Path(out_dir) / EXECUTIONS, lambda target: Path(target).write_text(text, encoding="utf-8"))


def _finite_or_none(record: dict) -> dict:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in record.items()}


def start_execution(out_dir: Path, command: str, machine: dict) -> int:
    """Record in ``DIR/executions.json`` an invocation that starts now (``status`` "running"); its index there."""
    records = read_executions(out_dir)
    records.append(
        {
            "command": command,
            "status": "running",
            "started_utc": now_utc(),
            "where": None,
            "chunks_run": 0,
            "runs_run": 0,
            "wall_s": None,
            "startup_s": None,
            "first_chunk_start_s": None,
            "cpu": machine["cpu"],
            "cores": machine["cores"],
        }
    )
    _write_executions(out_dir, records)
    return len(records) - 1


def finish_execution(
    out_dir: Path, index: int, status: str, execution=None, chunks_run: int = 0, runs_run: int = 0
) -> list[dict]:
    """Complete invocation ``index`` of ``DIR/executions.json``: its ``status`` ("complete", "interrupted",
    "failed") and what it ran (its :class:`.execution.ExecutionReport`, or the chunks it recorded); all of them."""
    records = read_executions(out_dir)
    record = records[index]
    record["status"] = status
    record["ended_utc"] = now_utc()
    if execution is not None:
        record.update(_finite_or_none(asdict(execution)))
    else:
        record.update(chunks_run=chunks_run, runs_run=runs_run)
    _write_executions(out_dir, records)
    return records


def read_ledger(out_dir: Path) -> list[dict]:
    """The records of ``DIR/chunks.jsonl``, a line each (a last line cut short by a kill is left out)."""
    path = Path(out_dir) / CHUNK_RECORDS
    if not path.is_file():
        return []
    records = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            record = json.loads(line)
        except ValueError:
            continue
        if isinstance(record, dict) and isinstance(record.get("chunk"), int):
            records.append(record)
    return records


def chunk_file_records(out_dir: Path, spec: StudySpec, chunk: int) -> list[dict]:
    """The records of chunk ``chunk``'s files as they are in the dataset (path, rows, SHA-256), as a task reports
    them."""
    paths = [runs_path(out_dir, chunk)] + [chunk_path(out_dir, chunk, scheme) for scheme in spec.chunk_files(chunk)]
    return [file_record(out_dir, path, pq.read_metadata(path).num_rows) for path in paths]


def reconcile_ledger(out_dir: Path, spec: StudySpec) -> list[str]:
    """Make ``DIR/chunks.jsonl`` cover the dataset exactly, before a resume: one record per complete chunk, in
    chunk order; a complete chunk that no record names (its task finished after its client stopped) is recorded
    from its files, and records of chunks that are not complete, or twice, are dropped.  What was done, a line
    each."""
    out_dir = Path(out_dir)
    done = completed_chunks(out_dir, spec)
    records = read_ledger(out_dir)
    kept: dict[int, dict] = {}
    for record in records:
        if record["chunk"] in done:
            kept.setdefault(record["chunk"], record)
    missing = sorted(done - set(kept))
    for chunk in missing:
        kept[chunk] = {"chunk": chunk, "files": chunk_file_records(out_dir, spec, chunk)}
    dropped = len(records) - (len(kept) - len(missing))
    notes = []
    if missing:
        notes.append(
            f"note: recorded {len(missing)} chunk{'s' * (len(missing) > 1)} that finished after their "
            "invocation stopped"
        )
    if dropped:
        notes.append(
            f"note: dropped {dropped} record{'s' * (dropped > 1)} of {CHUNK_RECORDS} that named no complete "
            "chunk, or one already named"
        )
    if missing or dropped or len(records) != len(kept):
        text = "".join(json.dumps(kept[c], sort_keys=True) + "\n" for c in sorted(kept))
        write_file(out_dir / CHUNK_RECORDS, text_writer(text))
    return notes
