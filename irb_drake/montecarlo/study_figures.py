"""The study's figures: the empirical distributions of each scheme, and its outcomes by kind of run."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from irb_drake.montecarlo.dataset_schema import PARTITION
from irb_drake.montecarlo.study_query import StudyQuery, sql_literal
from irb_drake.schemes.catalog import SCHEMES
from irb_drake.viz.palette import line_style

FIGURE_ECDF = "figures/study_ecdf.png"
FIGURE_KINDS = "figures/study_kinds.png"
#: Points of a scheme's empirical distribution function in the figure: below this many runs, every run.
ECDF_POINTS = 400


def _ecdf_points(query: StudyQuery, column: str, where: str, positive: bool) -> tuple[np.ndarray, np.ndarray]:
    """A scheme's empirical distribution function: every value below :data:`ECDF_POINTS` runs, else the order
    statistics at :data:`ECDF_POINTS` evenly spaced shares."""
    if positive:
        where = f"({where}) AND {column} > 0"
    n = query.count(f"({where}) AND {column} IS NOT NULL")
    if n == 0:
        return np.empty(0), np.empty(0)
    ranks = (
        list(range(1, n + 1))
        if n <= ECDF_POINTS
        else sorted({math.ceil(n * k / ECDF_POINTS) for k in range(1, ECDF_POINTS + 1)})
    )
    values = query.order_statistics(column, (), {(): (n, ranks)}, where).get((), {})
    return np.array([values[r] for r in ranks]), np.array(ranks) / n


def plot_ecdf(query: StudyQuery, schemes: list[str], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [
        ("final_translation_error_m", "final translation error [m], reachable targets", "target_reachable", True),
        ("peak_speed_fraction", "peak joint speed / its limit", "true", False),
        ("time_saturated_s", "time at a speed limit [s], runs that saturate", "true", False),
        ("time_singular_s", "time with sigma6 < epsilon [s]", "true", False),
    ]
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    for ax, (name, label, where, log) in zip(axes.ravel(), panels, strict=True):
        for i, scheme in enumerate(schemes):
            x, share = _ecdf_points(
                query, name, f"{PARTITION} = {sql_literal(scheme)} AND {where}", name == "time_saturated_s"
            )
            if len(x) == 0:
                continue
            if log:
                x = np.maximum(x, 1e-9)
            tag = f"{scheme} (n {len(x) if len(x) < ECDF_POINTS else 'many'})"
            if len(x) < 20:  # a few runs (the Diagram subsample): points, not a curve
                ax.plot(x, share, ls="none", marker="os^vD<>ph*"[i % 10], ms=6, color=line_style(i)["color"], label=tag)
            else:
                ax.step(x, share, where="post", label=scheme, **line_style(i))
        ax.set_xlabel(label)
        ax.set_ylabel("share of runs")
        if log:
            ax.set_xscale("log")
        ax.grid(alpha=0.3)
    handles, labels = max((ax.get_legend_handles_labels() for ax in axes.ravel()), key=lambda h: len(h[0]))
    if handles:  # one legend for the four panels, beside them, off the data
        fig.legend(handles, labels, fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.suptitle(
        "Empirical distribution functions, all kinds (each scheme its own dash pattern; few runs: points)", fontsize=11
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


def plot_kinds(query: StudyQuery, kinds: tuple[str, ...], schemes: list[str], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ours = [s for s in schemes if SCHEMES[s].batchable]
    spread = query.quantiles("final_translation_error_m", (PARTITION, "kind"), (0.05, 0.5, 0.95))
    rows = math.ceil(len(kinds) / 3)
    fig, axes = plt.subplots(rows, 3, figsize=(13, 3.5 * rows), sharey=True, squeeze=False)
    for ax in axes.ravel()[len(kinds) :]:  # a last row with fewer kinds
        ax.set_visible(False)
    for ax, kind in zip(axes.ravel(), kinds, strict=False):
        for i, scheme in enumerate(ours):
            n, q = spread.get((scheme, kind), (0, []))
            if not n:
                continue
            low, mid, high = (np.log10(max(t[0], 1e-6)) for t in q)
            ax.errorbar([i], [mid], yerr=[[mid - low], [high - mid]], fmt="o", capsize=4)
        ax.set_xticks(range(len(ours)), ours, rotation=45, fontsize=8)
        ax.set_title(kind, fontsize=10)
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("log10 final translation error [m]")
    fig.suptitle("Final translation error by kind (all targets): median, 5th and 95th percentiles", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
