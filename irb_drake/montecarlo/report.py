"""``study.md`` and its figures, computed from the study's dataset.

Medians and tails come with distribution-free confidence intervals from order
statistics (the binomial count of samples below a quantile, in its normal
approximation); rates come with Wilson score intervals.  Every number and
every threshold in the text is read from the dataset, the manifest or the
code's constants.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from irb_drake.io.outputs import Writer
from irb_drake.model.kinematics import elbow_singular_q3
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000
from irb_drake.montecarlo.dataset import DATASET_DIR, SCHEMA, StudySpec
from irb_drake.montecarlo.trajectories import (
    BLEND_FRACTION,
    DURATION_GRID_S,
    HALF_LENGTH_M,
    MEAN_SPEED_FRACTION,
    RANGE_MARGIN_RAD,
    SINGULARITY_KINDS,
)
from irb_drake.schemes.catalog import SCHEMES
from irb_drake.studies.paper_report import table_cell

#: Confidence level of every interval in the report, and its normal quantile.
CONFIDENCE = 0.95
_Z = 1.959963984540054
#: Tail quantile reported beside the median.
TAIL = 0.99
REPORT = "study.md"
FIGURE_ECDF = "figures/study_ecdf.png"
FIGURE_KINDS = "figures/study_kinds.png"


def quantile_interval(values: np.ndarray, p: float) -> tuple[float, float, float]:
    """The ``p`` quantile of ``values`` and a distribution-free confidence interval for it.

    The estimate is an order statistic (the inverted empirical distribution function); the interval is
    bounded by the order statistics of ranks ``n p -+ z sqrt(n p (1 - p))``.
    """
    x = np.sort(np.asarray(values, dtype=float))
    n = len(x)
    if n == 0:
        return math.nan, math.nan, math.nan
    half = _Z * math.sqrt(n * p * (1 - p))
    lo = min(n - 1, max(0, math.floor(n * p - half)))
    hi = min(n - 1, max(0, math.ceil(n * p + half)))
    return float(np.quantile(x, p, method="inverted_cdf")), float(x[lo]), float(x[hi])


def rate_interval(successes: int, n: int) -> tuple[float, float, float]:
    """A proportion and its Wilson score interval."""
    if n == 0:
        return math.nan, math.nan, math.nan
    p = successes / n
    centre = (p + _Z**2 / (2 * n)) / (1 + _Z**2 / n)
    half = _Z / (1 + _Z**2 / n) * math.sqrt(p * (1 - p) / n + _Z**2 / (4 * n * n))
    return p, max(0.0, centre - half), min(1.0, centre + half)


def _column(table: pa.Table, name: str) -> np.ndarray:
    return table[name].to_numpy(zero_copy_only=False)


def _select(table: pa.Table, **equal) -> pa.Table:
    for name, value in equal.items():
        table = table.filter(pc.equal(table[name], value))
    return table


def _schemes(table: pa.Table) -> list[str]:
    present = set(table["scheme"].to_pylist())
    return [name for name in SCHEMES if name in present]


def _fmt(x: float, digits: int = 3) -> str:
    if math.isnan(x):
        return "n/a"
    return f"{x:.{digits}g}" if abs(x) < 1e4 else f"{x:.3e}"


def _median_tail(values: np.ndarray, digits: int = 3) -> str:
    m, m_lo, m_hi = quantile_interval(values, 0.5)
    t, t_lo, t_hi = quantile_interval(values, TAIL)
    median = f"{_fmt(m, digits)} [{_fmt(m_lo, digits)}, {_fmt(m_hi, digits)}]"
    return median + f" | {_fmt(t, digits)} [{_fmt(t_lo, digits)}, {_fmt(t_hi, digits)}]"


def _rate(flags: np.ndarray) -> str:
    p, lo, hi = rate_interval(int(np.sum(flags)), len(flags))
    return f"{100 * p:.2f}% [{100 * lo:.2f}, {100 * hi:.2f}]"


def _scheme_table(table: pa.Table) -> list[str]:
    tail = f"p{round(100 * TAIL)}"
    lines = [
        f"| scheme | runs | final translation error, reachable targets [m]: median | {tail} | "
        f"peak speed / limit: median | {tail} | runs saturating | time singular [s]: median "
        "| runs with an estimate miss |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name in _schemes(table):
        rows = _select(table, scheme=name)
        reachable = _select(rows, target_reachable=True)
        misses = _column(rows, "estimate_misses")
        miss = "n/a" if np.all(np.isnan(misses.astype(float))) else _rate(misses > 0)
        lines.append(
            f"| {SCHEMES[name].label} (`{name}`) | {rows.num_rows} | "
            f"{_median_tail(_column(reachable, 'final_translation_error_m'))} | "
            f"{_median_tail(_column(rows, 'peak_speed_fraction'))} | "
            f"{_rate(_column(rows, 'time_saturated_s') > 0)} | "
            f"{_median_of('time_singular_s')(rows)} | {miss} |"
        )
    return lines


def _per_kind(table: pa.Table, title: str, schemes: list[str], cell) -> list[str]:
    """A table of one statistic, ``cell(values of a scheme and kind)``, per singularity kind and scheme."""
    out = [title, "", "| kind | " + " | ".join(f"`{s}`" for s in schemes) + " |", "|---|" + "---|" * len(schemes)]
    for kind in SINGULARITY_KINDS:
        cells = [cell(_select(table, scheme=s, kind=kind)) for s in schemes]
        out.append(f"| {kind} | " + " | ".join(cells) + " |")
    return [*out, ""]


def _median_of(name: str):
    return lambda rows: _fmt(quantile_interval(_column(rows, name), 0.5)[0])


def _share_of(name: str, digits: int):
    def cell(rows: pa.Table) -> str:
        values = _column(rows, name)
        return f"{100 * np.mean(values > 0):.{digits}f}%" if len(values) else "n/a"

    return cell


def _kind_tables(table: pa.Table) -> list[str]:
    schemes = _schemes(table)
    ours = [s for s in schemes if SCHEMES[s].batchable]
    return [
        *_per_kind(table, "Median final translation error [m], all targets (reachable or not):", schemes,
                   _median_of("final_translation_error_m")),
        *_per_kind(table, "Median peak joint speed / its limit:", schemes, _median_of("peak_speed_fraction")),
        *_per_kind(table, "Share of runs that saturate a joint:", schemes, _share_of("time_saturated_s", 1)),
        *_per_kind(table, "Median time with sigma6 < epsilon [s]:", schemes, _median_of("time_singular_s")),
        *_per_kind(table, "Share of runs with an estimate miss (our controller):", ours,
                   _share_of("estimate_misses", 2)),
    ]  # fmt: skip


def _trajectory_table(table: pa.Table) -> list[str]:
    reference = _select(table, scheme="dls-exact") if "dls-exact" in _schemes(table) else table
    lines = [
        "| kind | runs | target reachable | duration [s]: median "
        "| min sigma6 along the run (`dls-exact`): median | max |",
        "|---|---|---|---|---|---|",
    ]
    for kind in SINGULARITY_KINDS:
        rows = _select(reference, kind=kind)
        if rows.num_rows == 0:
            continue
        sigma = _column(rows, "min_sigma6")
        lines.append(
            f"| {kind} | {rows.num_rows} | {100 * _column(rows, 'target_reachable').mean():.0f}% | "
            f"{np.median(_column(rows, 'duration_s')):.2f} | {_fmt(np.median(sigma))} | {_fmt(sigma.max())} |"
        )
    return lines


def _plot_ecdf(table: pa.Table, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [
        ("final_translation_error_m", "final translation error [m], reachable targets", True, True),
        ("peak_speed_fraction", "peak joint speed / its limit", False, False),
        ("time_saturated_s", "time at a speed limit [s], runs that saturate", False, False),
        ("time_singular_s", "time with sigma6 < epsilon [s]", False, False),
    ]
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    colours = plt.get_cmap("tab10")
    for ax, (name, label, reachable_only, log) in zip(axes.ravel(), panels, strict=True):
        for i, scheme in enumerate(_schemes(table)):
            rows = _select(table, scheme=scheme)
            if reachable_only:
                rows = _select(rows, target_reachable=True)
            x = np.sort(_column(rows, name))
            if name == "time_saturated_s":
                x = x[x > 0]
            if len(x) == 0:
                continue
            style = "-" if SCHEMES[scheme].batchable else "--"
            ax.step(x, np.arange(1, len(x) + 1) / len(x), where="post", ls=style, color=colours(i % 10), label=scheme)
        ax.set_xlabel(label)
        ax.set_ylabel("share of runs")
        if log:
            ax.set_xscale("log")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Empirical distribution functions, all kinds (dashed: Diagram subsample)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _plot_kinds(table: pa.Table, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(13, 7), sharey=True)
    schemes = [s for s in _schemes(table) if SCHEMES[s].batchable]
    for ax, kind in zip(axes.ravel(), SINGULARITY_KINDS, strict=True):
        data = [
            np.log10(np.maximum(_column(_select(table, scheme=s, kind=kind), "final_translation_error_m"), 1e-6))
            for s in schemes
        ]
        keep = [i for i, d in enumerate(data) if len(d)]
        if keep:
            ax.violinplot([data[i] for i in keep], positions=keep, showmedians=True)
        ax.set_xticks(range(len(schemes)), schemes, rotation=45, fontsize=8)
        ax.set_title(kind, fontsize=10)
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("log10 final translation error [m]")
    fig.suptitle("Final translation error by singularity kind (all targets)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _schema_lines() -> list[str]:
    lines = ["| column | type | meaning |", "|---|---|---|"]
    for f in SCHEMA:
        lines.append(f"| `{f.name}` | {f.type} | {table_cell(f.metadata[b'description'].decode())} |")
    return lines


def _command(spec: StudySpec) -> str:
    p = spec.parameters
    return (
        f"irb-drake study --runs {spec.runs} --seed {spec.seed} --chunk-size {spec.chunk_size} "
        f"--diagram-every {spec.diagram_every} --epsilon {p.epsilon:g} --lambda-max {p.lambda_max:g} "
        f"--w-min {p.w_min:g} --feedback-gain {p.feedback_gain:g} --docs docs"
    )


def study_markdown(table: pa.Table, spec: StudySpec, executions: list[dict]) -> str:
    """The report of a finished study."""
    p = spec.parameters
    runs = len(set(table["run"].to_pylist()))
    sampled = _select(table, engine="diagram")
    sampled_runs = len(set(sampled["run"].to_pylist()))
    lines = [
        "# Monte Carlo singularity study",
        "",
        f"Generated by `{_command(spec)}`.",
        "",
        f"* {runs} runs of the IRb 2000 with the batch engine, each with {len(spec.batch_schemes)} schemes "
        f"({', '.join(f'`{s}`' for s in spec.batch_schemes)}): {table.num_rows - sampled.num_rows} simulations.",
        f"* Through the Drake Diagram, one run in {spec.diagram_every} ({sampled_runs} runs: every "
        f"{spec.diagram_every}th block of {len(SINGULARITY_KINDS)} runs, one of each kind) also with "
        f"{', '.join(f'`{s}`' for s in spec.diagram_schemes) or 'no scheme'}: {sampled.num_rows} simulations.",
        f"* Parameters: epsilon {p.epsilon:g}, lambda_max {p.lambda_max:g}, w_min {p.w_min:g}, "
        f"feedback gain {p.feedback_gain:g} 1/s, gain shaping {p.gain_shaping}, control period "
        f"{CONTROL_PERIOD_S * 1e3:g} ms; seed {spec.seed}, {spec.chunks} chunks of {spec.chunk_size} runs.",
    ]
    for e in executions:
        if e["chunks_run"]:
            rate = e["runs_run"] / e["wall_s"] if e["wall_s"] > 0 else 0.0
            lines.append(
                f"* Computed: {e['chunks_run']} chunks ({e['runs_run']} runs) {e['where']} on {e['cpu']}, "
                f"{e['cores']} cores, in {e['wall_s']:.1f} s after {e['startup_s']:.1f} s of start: {rate:.1f} runs/s."
            )
    elbow = elbow_singular_q3()
    lines += [
        "",
        "## Trajectories",
        "",
        f"Each run is a straight line of half-length {HALF_LENGTH_M[0]:g} to {HALF_LENGTH_M[1]:g} m through the "
        f"end-effector position of a singular configuration q_s of its kind, at the orientation of q_s, starting "
        f"from the inverse kinematics on the branch of q_s; q_s and the start keep {RANGE_MARGIN_RAD:g} rad from "
        f"the joint ranges; the duration is drawn from {', '.join(f'{d:g}' for d in DURATION_GRID_S)} s among "
        f"those that keep the exact solution's mean joint speeds under {MEAN_SPEED_FRACTION:g} of the limits, "
        f"with blends of {BLEND_FRACTION:g} of the duration.  `reach` holds joint 3 at its upper limit "
        f"({IRB2000.q_max_rad[2]:g} rad); the elbow's kinematic singularities, q3 = "
        f"{', '.join(f'{x:.3f}' for x in elbow)} rad, lie outside its range.",
        "",
        *_trajectory_table(table),
        "",
        "## By scheme",
        "",
        f"Medians and {round(100 * TAIL)}th percentiles with {round(100 * CONFIDENCE)}% confidence intervals in "
        "brackets (order statistics); shares with Wilson intervals.",
        "",
        *_scheme_table(table),
        "",
        f"![ECDFs]({FIGURE_ECDF})",
        "",
        "## By singularity kind",
        "",
        *_kind_tables(table),
        "",
        f"![by kind]({FIGURE_KINDS})",
        "",
        f"## The dataset: `{DATASET_DIR}`",
        "",
        f"One Parquet file per chunk, one row per run and scheme ({table.num_rows} rows here):",
        "",
        *_schema_lines(),
        "",
    ]
    return "\n".join(lines)


def study_writers(table: pa.Table, spec: StudySpec, executions: list[dict]) -> dict[str, Writer]:
    """Writers of ``study.md`` and its figures, by path relative to the output (or documents) folder."""
    text = study_markdown(table, spec, executions)
    return {
        REPORT: lambda path: Path(path).write_text(text, encoding="utf-8"),
        FIGURE_ECDF: lambda path: _plot_ecdf(table, Path(path)),
        FIGURE_KINDS: lambda path: _plot_kinds(table, Path(path)),
    }
