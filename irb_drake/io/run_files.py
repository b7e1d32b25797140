"""The files of a run: ``summary.json`` and the logs as ``log.npz``, ``log.csv``, ``log.mat``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, cast

import numpy as np

from irb_drake.io.outputs import text_writer, write_tree


class RunResult(Protocol):
    """What a run's files are written from (:class:`irb_drake.sim.simulation.CaseResult` is one)."""

    case: Any  # has .name
    logs: dict[str, np.ndarray]
    summary: Any  # a RunSummary: .to_json()


def _write_npz(logs: dict[str, np.ndarray], joint_names: list[str]) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        arrays = {**logs, "joint_names": np.array(joint_names)}  # a string array: no pickle needed to read it
        with path.open("wb") as f:
            np.savez_compressed(f, **cast(dict[str, Any], arrays))

    return write


def csv_columns(logs: dict[str, np.ndarray]) -> tuple[list[str], np.ndarray]:
    """Column names and the (samples, columns) table of the logs.

    A signal of one component keeps its name; a signal of n components becomes
    ``name_1`` .. ``name_n`` (joints and components numbered from 1).
    """
    names, columns = [], []
    for name, data in logs.items():
        data = np.asarray(data, dtype=float).reshape(len(data), -1)
        if data.shape[1] == 1:
            names.append(name)
        else:
            names += [f"{name}_{i + 1}" for i in range(data.shape[1])]
        columns.append(data)
    return names, np.hstack(columns)


def _write_csv(logs: dict[str, np.ndarray]) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        names, table = csv_columns(logs)
        np.savetxt(path, table, delimiter=",", header=",".join(names), comments="", fmt="%.17g")

    return write


def _write_mat(logs: dict[str, np.ndarray], case_name: str, joint_names: list[str]) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        from scipy.io import savemat

        names = np.array(joint_names, dtype=object)  # a cell array of strings in MATLAB
        savemat(path, {**logs, "case_name": case_name, "joint_names": names}, do_compression=True, oned_as="column")

    return write


def run_writers(result: RunResult, formats: tuple[str, ...] = ("npz",)) -> dict[str, Callable[[Path], None]]:
    """The files of one run: ``summary.json`` and the logs in ``formats`` (npz, csv, mat)."""
    writers = {"summary.json": text_writer(result.summary.to_json())}
    makers = {
        "npz": lambda: _write_npz(result.logs, result.summary.joint_names),
        "csv": lambda: _write_csv(result.logs),
        "mat": lambda: _write_mat(result.logs, result.case.name, result.summary.joint_names),
    }
    for fmt in formats:
        writers[f"log.{fmt}"] = makers[fmt]()
    return writers


def write_run(result: RunResult, out_dir: Path, formats: tuple[str, ...] = ("npz",)) -> list[Path]:
    """Write ``summary.json`` and the logs (``log.npz`` by default) of a run as ``out_dir``, replacing it whole."""
    return write_tree(out_dir, run_writers(result, formats))
