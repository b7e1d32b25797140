"""``irb-drake study-verify``: a study folder's files held against its ledger, ``chunks.jsonl``.

Each record of the ledger names a chunk's files with their row counts and SHA-256, as the task that wrote them
reported them.  A folder verifies when the ledger covers the dataset exactly: every chunk of the study is recorded
once, every recorded file is there with its rows and digest, and the dataset holds no chunk file the ledger does
not name.
"""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq

from irb_drake.montecarlo.dataset import chunk_path, dataset_chunk_files, file_sha256, runs_path
from irb_drake.montecarlo.ledger import read_ledger
from irb_drake.montecarlo.study_spec import StudySpec


def verify_study(out_dir: Path, spec: StudySpec) -> list[str]:
    """What does not hold in the study folder ``out_dir`` of ``spec``, a line each; none where it verifies."""
    out_dir = Path(out_dir)
    problems: list[str] = []
    named: set[str] = set()
    seen: set[int] = set()
    for record in read_ledger(out_dir):
        chunk = record["chunk"]
        if chunk in seen:
            problems.append(f"chunk {chunk} is recorded more than once")
            continue
        seen.add(chunk)
        if not 0 <= chunk < spec.chunks:
            problems.append(f"chunk {chunk} is recorded, but the study has chunks 0..{spec.chunks - 1}")
            continue
        expected = {runs_path(out_dir, chunk).relative_to(out_dir).as_posix()} | {
            chunk_path(out_dir, chunk, scheme).relative_to(out_dir).as_posix() for scheme in spec.chunk_files(chunk)
        }
        files = record.get("files") if isinstance(record.get("files"), list) else []
        paths = {f.get("path") for f in files if isinstance(f, dict)}
        if paths != expected:
            problems.append(
                f"chunk {chunk}'s record names other files than the study's ({len(paths)} for {len(expected)})"
            )
        for entry in files:
            if not isinstance(entry, dict) or not isinstance(entry.get("path"), str):
                continue
            named.add(entry["path"])
            problems += _file_problems(out_dir / entry["path"], entry)
    missing = sorted(set(range(spec.chunks)) - seen) if spec.chunks <= 10**7 else []
    if missing:
        shown = ", ".join(str(c) for c in missing[:10]) + (", ..." if len(missing) > 10 else "")
        problems.append(f"{len(missing)} chunk{'s' * (len(missing) > 1)} not recorded: {shown}")
    for path in dataset_chunk_files(out_dir):
        if path.relative_to(out_dir).as_posix() not in named:
            problems.append(f"{path.relative_to(out_dir).as_posix()} is in the dataset but not in the ledger")
    return problems


def _file_problems(path: Path, entry: dict) -> list[str]:
    relative = entry["path"]
    if not path.is_file():
        return [f"{relative} is recorded but missing"]
    try:
        rows = pq.read_metadata(path).num_rows
    except Exception as err:  # pyarrow's errors of a damaged file are of several types
        return [f"{relative} cannot be read ({type(err).__name__})"]
    problems = []
    if rows != entry.get("rows"):
        problems.append(f"{relative} has {rows} rows, the ledger says {entry.get('rows')}")
    if file_sha256(path) != entry.get("sha256"):
        problems.append(f"{relative}'s SHA-256 is not the one recorded: the file changed after it was written")
    return problems
