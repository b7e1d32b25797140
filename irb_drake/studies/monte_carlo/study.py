"""``irb-drake study``: the Monte Carlo singularity study, from its output folder to its report.

``DIR/study.json`` names the study (:class:`.dataset.StudySpec`) and is
written first; ``DIR/results.parquet`` fills chunk by chunk;
``DIR/executions.json`` lists each invocation's place, chunks and time; ``DIR/study.md``
and ``DIR/figures/`` are written when every chunk is in.  Without
``resume`` the folder must be new or empty (or, with ``force`` or as the
default place under ``runs/``, it is removed first); with ``resume`` it must
hold the same study, whose missing chunks are then run.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

from irb_drake.errors import InputError, quote
from irb_drake.io.outputs import check_output_dir, write_into
from irb_drake.studies.monte_carlo.dataset import (
    MANIFEST,
    StudySpec,
    read_manifest,
    read_results,
    record_execution,
    write_manifest,
)
from irb_drake.studies.monte_carlo.execution import ExecutionReport, run_chunks
from irb_drake.studies.monte_carlo.report import study_writers


@dataclass
class StudyResult:
    out_dir: Path
    execution: ExecutionReport
    rows: int
    files: list[Path]


def prepare_out_dir(out_dir: Path, spec: StudySpec, *, resume: bool, force: bool, owned: bool) -> Path:
    """Check ``out_dir`` for the study, before any work; start it (the manifest) unless resuming."""
    out_dir = Path(out_dir)
    if resume:
        if not (out_dir / MANIFEST).is_file():
            raise InputError("--resume", f"{quote(str(out_dir))} holds no study to resume (no {MANIFEST})")
        held = read_manifest(out_dir)
        if held != spec:
            changed = [name for name in spec.to_json() if spec.to_json()[name] != held.to_json()[name]]
            raise InputError("--resume", f"{quote(str(out_dir))} holds another study (its {', '.join(changed)} differ)")
        return out_dir
    out_dir = check_output_dir("--out", out_dir, force=force, owned=owned)
    if out_dir.is_dir():
        shutil.rmtree(out_dir)
    write_manifest(out_dir, spec)
    return out_dir


def run_study(
    spec: StudySpec,
    out_dir: Path,
    *,
    machine: dict,
    workers: int | None = None,
    scheduler: str | None = None,
    connect_timeout_s: float | None = None,
    docs: Path | None = None,
    progress: bool = True,
    on_chunk=None,
) -> StudyResult:
    """Run the chunks still missing from ``out_dir`` (prepared by :func:`prepare_out_dir`), then the report."""
    options = {} if connect_timeout_s is None else {"connect_timeout_s": connect_timeout_s}
    execution = run_chunks(
        spec, out_dir, workers=workers, scheduler=scheduler, progress=progress, on_chunk=on_chunk, **options
    )
    executions = record_execution(out_dir, execution, machine)
    table = read_results(out_dir)
    writers = study_writers(table, spec, executions)
    files = write_into(out_dir, writers)
    if docs is not None:
        files += write_into(docs, writers)
    return StudyResult(out_dir, execution, table.num_rows, files)
