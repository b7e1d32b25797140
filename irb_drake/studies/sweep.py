"""``irb-drake sweep``: the accuracy / feasibility trade-off over epsilon, lambda_max and w_min.

Runs Trajectory 1 (weighted DLS, no feedback) for every point of a grid in the
batch engine and plots the final translation error against the peak joint
speed, the trade-off between accuracy and feasibility that the damping
factor and the singular region set (paper, Section III).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from pathlib import Path

import numpy as np

from irb_drake.analysis.summary import applied_joint_velocities, error_norms, peak_joint_speeds
from irb_drake.errors import InputError, quote
from irb_drake.io.cases import BUILTIN_CASES, Case
from irb_drake.io.outputs import Writer, text_writer
from irb_drake.io.parameters import IKParameters
from irb_drake.loop.batch import simulate_batch
from irb_drake.model.robot import IRB2000

#: The most values one axis of the grid may have.
MAX_GRID_COUNT = 1000
DEFAULT_GRID = {
    "epsilon": np.linspace(0.01, 0.12, 12),
    "lambda_max": np.linspace(0.0, 0.12, 13),
    "w_min": np.linspace(0.0, 1.0, 11),
}


@dataclasses.dataclass(frozen=True)
class SweepPoint:
    epsilon: float
    lambda_max: float
    w_min: float
    final_translation_error_m: float
    final_orientation_error_rad: float
    peak_joint_speed_rad_s: float
    peak_speed_fraction_of_limit: float


def grid_cases(base: Case, grid: dict[str, np.ndarray]) -> list[Case]:
    """One case per grid point (the base case's trajectory and other parameters)."""
    cases = []
    for i, (eps, lam, w_min) in enumerate(itertools.product(grid["epsilon"], grid["lambda_max"], grid["w_min"])):
        ik = dataclasses.replace(base.ik, epsilon=float(eps), lambda_max=float(lam), w_min=float(w_min))
        cases.append(base.replace(name=f"{base.name}-{i}", ik=ik))
    return cases


def run_sweep(base: Case | None = None, grid: dict[str, np.ndarray] | None = None) -> tuple[list[SweepPoint], float]:
    """All grid points; returns the points and the batch engine's wall time [s]."""
    base = base or BUILTIN_CASES["traj1-wdls"]
    grid = grid or DEFAULT_GRID
    cases = grid_cases(base, grid)
    start = time.perf_counter()
    result = simulate_batch(cases, record=("qdot", "translation_error", "orientation_error"))
    wall = time.perf_counter() - start
    e_t, e_o = (norms[:, -1] for norms in error_norms(result.logs))
    peaks = peak_joint_speeds(applied_joint_velocities(result.logs))
    peak = peaks.max(axis=-1)
    fraction = (peaks / IRB2000.speed_limits).max(axis=-1)
    points = [
        SweepPoint(c.ik.epsilon, c.ik.lambda_max, c.ik.w_min, float(a), float(b), float(p), float(f))
        for c, a, b, p, f in zip(cases, e_t, e_o, peak, fraction, strict=True)
    ]
    return points, wall


def plot_sweep(points: list[SweepPoint], path: Path, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    speed = np.array([p.peak_joint_speed_rad_s for p in points])
    error = np.array([p.final_translation_error_m for p in points])
    for ax, key, label in ((axes[0], "lambda_max", "lambda_max"), (axes[1], "w_min", "w_min")):
        colour = np.array([getattr(p, key) for p in points])
        sc = ax.scatter(speed, error, c=colour, s=8, cmap="viridis")
        fig.colorbar(sc, ax=ax, label=label)
        ax.set_xlabel("peak joint speed [rad/s]")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
        ax.axvline(IRB2000.speed_limits.max(), color="tab:red", lw=0.8, ls="-.", label="fastest joint's limit")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("final translation error [m]")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def sweep_writers(points: list[SweepPoint], title: str) -> dict[str, Writer]:
    """``sweep_traj1.csv`` (the points, 9 digits) and ``sweep_traj1.png`` (the figure)."""
    fields = [f.name for f in dataclasses.fields(SweepPoint)]
    rows = [",".join(fields)] + [",".join(f"{getattr(p, f):.9g}" for f in fields) for p in points]
    return {
        "sweep_traj1.csv": text_writer("\n".join(rows) + "\n"),
        "sweep_traj1.png": lambda path: plot_sweep(points, path, title),
    }


def parse_grid(text: str | None, name: str) -> np.ndarray | None:
    """``"start:stop:count"`` -> a linspace, validated (the count before anything is allocated, and every value as
    the parameter it sets); None keeps the default."""
    if text is None:
        return None
    option = f"--{name.replace('_', '-')}"
    try:
        start_text, stop_text, count_text = text.split(":")
        start, stop, count = float(start_text), float(stop_text), int(count_text)
    except ValueError:
        raise InputError(option, f"must be start:stop:count, got {quote(text)}") from None
    if not 1 <= count <= MAX_GRID_COUNT:
        raise InputError(option, f"count must be in [1, {MAX_GRID_COUNT}], got {quote(count_text)}")
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise InputError(option, f"start and stop must be finite numbers, got {quote(text)}")
    values = np.linspace(start, stop, count)
    for value in values:
        try:
            dataclasses.replace(IKParameters(), **{name: float(value)})
        except InputError as err:
            raise InputError(option, f"{value:g}: {err.message}") from None
    return values
