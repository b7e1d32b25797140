"""Write a run's results to a directory, all files or none."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .simulation import CaseResult


def write_files_atomically(out_dir: Path, writers: dict[str, Callable[[Path], None]]) -> list[Path]:
    """Create every file in a staging directory, then move them all into ``out_dir``.

    ``writers`` maps file names to functions that write the file at the given
    path. If any writer fails, nothing is moved and the staging directory is
    removed, so ``out_dir`` never holds a partial set from this call.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".staging-", dir=out_dir))
    try:
        for name, write in writers.items():
            write(staging / name)
        final = []
        for name in writers:
            os.replace(staging / name, out_dir / name)
            final.append(out_dir / name)
        return final
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _write_json(data: dict) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        path.write_text(json.dumps(data, indent=2) + "\n")

    return write


def _write_npz(logs: dict[str, np.ndarray]) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        with path.open("wb") as f:
            np.savez_compressed(f, **logs)

    return write


def run_writers(result: CaseResult) -> dict[str, Callable[[Path], None]]:
    """The files of one run: ``summary.json`` and ``log.npz``."""
    return {"summary.json": _write_json(result.summary), "log.npz": _write_npz(result.logs)}


def write_run(result: CaseResult, out_dir: Path) -> list[Path]:
    """Write ``summary.json`` and ``log.npz`` of a run into ``out_dir``."""
    return write_files_atomically(out_dir, run_writers(result))
