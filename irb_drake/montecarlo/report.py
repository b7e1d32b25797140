"""``study.md`` and its figures, computed from the study's dataset with duckdb, in bounded memory.

The report never holds the dataset: duckdb reads the Parquet files (a scheme's folder at a time where it can)
under :data:`MEMORY_LIMIT`, spilling to a temporary folder beside it, and returns only counts and the order
statistics the report prints.  Quantiles are exact order statistics: the ``p`` quantile of n values is the one
of rank ``ceil(n p)`` (the inverted empirical distribution function; for the median of an even n, the lower of
the middle two, where pandas and duckdb's ``median`` average them).  Their confidence intervals are
distribution-free, from exact binomial ranks (:func:`quantile_ranks`); where n is too small for the level, the
side that no order statistic bounds reads "n/a".  Rates come with Wilson score intervals.  Every cell states its
n.  Every number and every threshold in the text is read from the dataset, the manifest or the code's constants.
"""

from __future__ import annotations

import contextlib
import errno
import math
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np
import pyarrow as pa
from scipy import stats

from irb_drake.errors import first_line
from irb_drake.io.outputs import Writer
from irb_drake.model.kinematics import elbow_singular_q3
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000
from irb_drake.montecarlo.arm_trajectories import (
    IK_SUBSTEPS,
    KIND_PROBE_DRAWS,
    KIND_SEPARATION,
    SEARCH_POINTS,
    SEARCH_SPAN_RAD,
    SEARCH_SWEEPS,
    SINGULAR_SIGMA,
    lacking_kinds,
)
from irb_drake.montecarlo.chunk import study_model
from irb_drake.montecarlo.cli_options import DIAGRAM_SCHEMES
from irb_drake.montecarlo.dataset import DATASET_DIR, PARTITION, RUNS_DIR, RUNS_SCHEMA, SCHEMA, dataset_files
from irb_drake.montecarlo.study_spec import StudySpec
from irb_drake.montecarlo.trajectories import (
    BLEND_FRACTION,
    DURATION_GRID_S,
    HALF_LENGTH_M,
    MEAN_SPEED_FRACTION,
    RANGE_MARGIN_RAD,
)
from irb_drake.schemes.catalog import SCHEMES
from irb_drake.studies.paper_report import table_cell

#: Confidence level of every interval in the report, and its normal quantile (for Wilson's intervals).
CONFIDENCE = 0.95
_Z = 1.959963984540054
#: Tail quantile reported beside the median.
TAIL = 0.99
REPORT = "study.md"
FIGURE_ECDF = "figures/study_ecdf.png"
FIGURE_KINDS = "figures/study_kinds.png"
#: What duckdb may hold in memory while it reads the dataset.
MEMORY_LIMIT = "512MB"
#: A group of at most this many values is ranked by duckdb's ``quantile_disc``, which holds them all (8 bytes
#: each); a larger one by counting its values in buckets (:meth:`StudyQuery.select`), which holds at most this many.
EXACT_GROUP_VALUES = 1 << 24
#: Buckets of one counting pass of :meth:`StudyQuery.select`.
SELECTION_BUCKETS = 4096
#: The dataset's columns the report reads.
REPORT_COLUMNS = (
    PARTITION,
    "engine",
    "kind",
    "run",
    "target_reachable",
    "duration_s",
    "final_translation_error_m",
    "peak_speed_fraction",
    "time_saturated_s",
    "time_singular_s",
    "min_sigma6",
    "estimate_misses",
    "faulted",
)
#: Points of a scheme's empirical distribution function in the figure: below this many runs, every run.
ECDF_POINTS = 400


def quantile_ranks(n: int, p: float, confidence: float = CONFIDENCE) -> tuple[int, int | None, int | None]:
    """1-based ranks of the ``p`` quantile of n values and of its confidence interval's bounds.

    The estimate is rank ``ceil(n p)``.  With B the binomial distribution of n trials of probability p (the count
    of values below the quantile), the lower bound is the order statistic of the largest rank l with
    ``P(B < l) <= (1 - confidence) / 2`` and the upper one of the smallest rank u with
    ``P(B >= u) <= (1 - confidence) / 2``: ``P(X_(l) <= x_p <= X_(u)) >= confidence`` for any continuous
    distribution.  None where no rank qualifies (n too small for the level on that side).
    """
    if n <= 0:
        raise ValueError("no values")
    alpha = (1.0 - confidence) / 2.0
    estimate = min(n, max(1, math.ceil(n * p - 1e-12)))
    # P(B < l) = cdf(l - 1): the largest l in 1..n with cdf(l - 1) <= alpha
    l_rank = int(stats.binom.ppf(alpha, n, p))  # the smallest k with cdf(k) >= alpha
    while l_rank >= 1 and stats.binom.cdf(l_rank - 1, n, p) > alpha:
        l_rank -= 1
    while l_rank + 1 <= n and stats.binom.cdf(l_rank, n, p) <= alpha:
        l_rank += 1
    # P(B >= u) = sf(u - 1): the smallest u in 1..n with sf(u - 1) <= alpha
    u_rank = int(stats.binom.isf(alpha, n, p)) + 1
    while u_rank - 1 >= 1 and stats.binom.sf(u_rank - 2, n, p) <= alpha:
        u_rank -= 1
    while u_rank <= n and stats.binom.sf(u_rank - 1, n, p) > alpha:
        u_rank += 1
    return estimate, (l_rank if l_rank >= 1 else None), (u_rank if u_rank <= n else None)


def quantile_interval(values: np.ndarray, p: float) -> tuple[float, float, float]:
    """The ``p`` quantile of ``values`` and its confidence interval (:func:`quantile_ranks`), NaN where none."""
    x = np.sort(np.asarray(values, dtype=float))
    if len(x) == 0:
        return math.nan, math.nan, math.nan
    estimate, lo, hi = quantile_ranks(len(x), p)
    return float(x[estimate - 1]), (float(x[lo - 1]) if lo else math.nan), (float(x[hi - 1]) if hi else math.nan)


def rate_interval(successes: int, n: int) -> tuple[float, float, float]:
    """A proportion and its Wilson score interval."""
    if n == 0:
        return math.nan, math.nan, math.nan
    p = successes / n
    centre = (p + _Z**2 / (2 * n)) / (1 + _Z**2 / n)
    half = _Z / (1 + _Z**2 / n) * math.sqrt(p * (1 - p) / n + _Z**2 / (4 * n * n))
    return p, max(0.0, centre - half), min(1.0, centre + half)


class StudyQuery:
    """duckdb over the study's Parquet files, in bounded memory: counts and exact order statistics per group."""

    def __init__(self, files: Iterable[Path], scratch: Path):
        import duckdb

        self.files = [str(p) for p in files]
        self.scratch = Path(scratch)
        # a database file in the scratch folder: the columns the report reads are copied in once, in duckdb's own
        # format, and every query after that reads them from there (its buffer manager spills to the folder)
        with self._io_errors():
            self.db = duckdb.connect(
                str(self.scratch / "report.duckdb"),
                config={
                    "memory_limit": MEMORY_LIMIT,
                    "temp_directory": str(scratch),
                    "preserve_insertion_order": False,
                },
            )
        columns = ", ".join(REPORT_COLUMNS)
        if self.files:
            listing = "[" + ", ".join("'" + f.replace("'", "''") + "'" for f in self.files) + "]"
            self.rows(
                f"CREATE TABLE rows AS SELECT {columns} FROM read_parquet({listing}, hive_partitioning = true, "
                f"hive_types = {{'{PARTITION}': VARCHAR}})"
            )
        else:
            empty = ", ".join(f"CAST(NULL AS VARCHAR) AS {name}" for name in REPORT_COLUMNS)
            self.rows(f"CREATE TABLE rows AS SELECT {empty} WHERE false")

    @contextlib.contextmanager
    def _io_errors(self) -> Iterator[None]:
        """duckdb's failures to write its database or spill files (a full temporary folder) as the
        :class:`OSError` they are, naming the folder: one line and exit code 1 on the command line."""
        import duckdb

        try:
            yield
        except (duckdb.IOException, duckdb.TransactionException, duckdb.OutOfMemoryException) as err:
            text = first_line(err)
            code = errno.ENOSPC if "No space left" in text else errno.EIO
            message = os.strerror(code) if code == errno.ENOSPC else f"the report's database failed: {text}"
            raise OSError(code, message, str(self.scratch)) from None

    def rows(self, sql: str, *params) -> list[tuple]:
        with self._io_errors():
            return self.db.execute(sql, list(params)).fetchall()

    def count(self, where: str = "true") -> int:
        return self.rows(f"SELECT count(*) FROM rows WHERE {where}")[0][0]

    def distinct(self, column: str, where: str = "true") -> list:
        return [r[0] for r in self.rows(f"SELECT DISTINCT {column} FROM rows WHERE {where} ORDER BY 1")]

    def order_statistics(
        self, column: str, groups: tuple[str, ...], wanted: dict[tuple, tuple[int, list[int]]], where: str = "true"
    ) -> dict[tuple, dict[int, float]]:
        """The values of 1-based ranks of ``column`` (nulls left out) within each group (a tuple of the ``groups``
        columns' values): ``wanted[group] = (n, ranks)``, n the group's count; ``{group: {rank: value}}``.

        A group of at most :data:`EXACT_GROUP_VALUES` values is one query of :meth:`ranked`, which holds one
        group's values at a time, never the dataset; a larger group goes through :meth:`select`, which holds at
        most that many.
        """
        out: dict[tuple, dict[int, float]] = {}
        for key, (n, ranks) in wanted.items():
            if not ranks:
                continue
            condition = "".join(f" AND {g} = ?" for g in groups)
            if n > EXACT_GROUP_VALUES:
                out[key] = self.select(column, f"({where}){condition}", key, ranks)
            else:
                out[key] = self.ranked(column, f"({where}){condition}", key, n, ranks)
        return out

    def ranked(self, column: str, where: str, params, n: int, ranks: list[int]) -> dict[int, float]:
        """The values of the 1-based ``ranks`` of ``column`` among the ``n`` non-null values of the rows of
        ``where`` (``params`` for its placeholders), in one query of duckdb's ``quantile_disc``, which holds them
        all: the inverted empirical distribution function (rank ``ceil(n f)``, tested), so the fraction
        ``(r - 1/2) / n`` is rank r exactly."""
        (values,) = self.rows(
            f"SELECT quantile_disc({column}, ?::DOUBLE[]) FROM rows WHERE {column} IS NOT NULL AND ({where})",
            [(r - 0.5) / n for r in ranks],
            *params,
        )[0]
        return {r: float(v) for r, v in zip(ranks, values, strict=True)}

    def select(self, column: str, where: str, params, ranks: list[int]) -> dict[int, float]:
        """The values of the 1-based ``ranks`` of ``column`` (nulls left out) in the rows of ``where`` (``params``
        for its placeholders), exactly, holding at most :data:`EXACT_GROUP_VALUES` values.

        One streaming aggregate counts the values in :data:`SELECTION_BUCKETS` equal buckets of their range.  A run
        of consecutive buckets that holds ranks and at most that many values in all is ranked at once
        (:meth:`ranked`); a bucket that holds ranks and more values is counted again the same way, within it.  The
        buckets are kept by the same expression that counted them, so no value changes bucket; a range of one
        value is that value.
        """
        where = f"{column} IS NOT NULL AND ({where})"
        n, lo, hi = self.rows(f"SELECT count(*), min({column}), max({column}) FROM rows WHERE {where}", *params)[0]
        if lo == hi:
            return dict.fromkeys(ranks, float(lo))
        if n <= EXACT_GROUP_VALUES or not math.isfinite(hi - lo):
            return self.ranked(column, where, params, n, ranks)
        scale = SELECTION_BUCKETS / (hi - lo)
        bucket = f"least(floor(({column} - ?) * ?), {SELECTION_BUCKETS - 1})"
        counts = self.rows(
            f"SELECT {bucket} AS b, count(*) FROM rows WHERE {where} GROUP BY b ORDER BY b", lo, scale, *params
        )
        out: dict[int, float] = {}
        run: list = []  # [first bucket, last bucket, values below it, values in it, its ranks]

        def rank_run() -> None:
            if run and run[4]:
                first, last, below, count, wanted = run
                values = self.ranked(
                    column,
                    f"{where} AND {bucket} BETWEEN ? AND ?",
                    [*params, lo, scale, first, last],
                    count,
                    [r - below for r in wanted],
                )
                out.update({r + below: v for r, v in values.items()})
            run.clear()

        pending, below = sorted(ranks), 0
        for b, count in counts:
            mine = [r for r in pending if below < r <= below + count]
            if mine and count > EXACT_GROUP_VALUES:
                rank_run()
                inner = self.select(
                    column, f"{where} AND {bucket} = ?", [*params, lo, scale, b], [r - below for r in mine]
                )
                out.update({r + below: v for r, v in inner.items()})
            elif run and run[3] + count <= EXACT_GROUP_VALUES:
                run[1], run[3] = b, run[3] + count
                run[4].extend(mine)
            else:
                rank_run()
                if mine:
                    run.extend([b, b, below, count, mine])
            below += count
        rank_run()
        return out

    def quantiles(self, column: str, groups: tuple[str, ...], ps: tuple[float, ...], where: str = "true"):
        """Per group: n and, for each p of ``ps``, the quantile and its interval bounds (NaN where none)."""
        keys = ", ".join(groups)
        counts = self.rows(
            f"SELECT {keys + ',' if keys else ''} count({column}) FROM rows WHERE ({where}) "
            f"{'GROUP BY ' + keys if keys else ''}"
        )
        ranks = {tuple(r[:-1]): [quantile_ranks(r[-1], p) for p in ps] for r in counts if r[-1] > 0}
        sizes = {tuple(r[:-1]): r[-1] for r in counts}
        wanted = {key: (sizes[key], sorted({x for triple in rs for x in triple if x})) for key, rs in ranks.items()}
        values = self.order_statistics(column, groups, wanted, where)
        out = {tuple(r[:-1]): (r[-1], [(math.nan,) * 3] * len(ps)) for r in counts}
        for key, rs in ranks.items():
            got = values.get(key, {})
            out[key] = (
                out[key][0],
                [tuple(got[x] if x else math.nan for x in triple) for triple in rs],
            )
        return out


def _fmt(x: float, digits: int = 3) -> str:
    if math.isnan(x):
        return "n/a"
    return f"{x:.{digits}g}" if abs(x) < 1e4 else f"{x:.3e}"


def _interval(triple: tuple[float, float, float]) -> str:
    return f"{_fmt(triple[0])} [{_fmt(triple[1])}, {_fmt(triple[2])}]"


def _rate(successes: int, n: int) -> str:
    p, lo, hi = rate_interval(successes, n)
    if n == 0:
        return "n/a"
    return f"{100 * p:.2f}% [{100 * lo:.2f}, {100 * hi:.2f}], n = {n}"


def _schemes(query: StudyQuery) -> list[str]:
    present = set(query.distinct(PARTITION))
    return [name for name in SCHEMES if name in present]


def _quote(value: str) -> str:
    return "'" + str(value).replace("'", "''") + "'"


def _scheme_table(query: StudyQuery, schemes: list[str]) -> list[str]:
    tail = f"p{round(100 * TAIL)}"
    error = query.quantiles("final_translation_error_m", (PARTITION,), (0.5, TAIL), "target_reachable")
    speed = query.quantiles("peak_speed_fraction", (PARTITION,), (0.5, TAIL))
    singular = query.quantiles("time_singular_s", (PARTITION,), (0.5,))
    counts = {
        r[0]: r[1:]
        for r in query.rows(
            f"SELECT {PARTITION}, count(*), count_if(time_saturated_s > 0), count(estimate_misses), "
            f"count_if(estimate_misses > 0) FROM rows GROUP BY {PARTITION}"
        )
    }
    lines = [
        f"| scheme | runs | final translation error, reachable targets [m]: median | {tail} "
        f"| peak speed / limit: median | {tail} | runs saturating | time singular [s]: median "
        "| runs with an estimate miss |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name in schemes:
        n, saturating, with_estimates, missing = counts[name]
        e_n, (e_median, e_tail) = error.get((name,), (0, [(math.nan,) * 3] * 2))
        s_n, (s_median, s_tail) = speed[(name,)]
        miss = _rate(missing, with_estimates) if with_estimates else "n/a (no estimate)"
        lines.append(
            f"| {SCHEMES[name].label} (`{name}`) | {n} | {_interval(e_median)}, n = {e_n} | {_interval(e_tail)} "
            f"| {_interval(s_median)}, n = {s_n} | {_interval(s_tail)} | {_rate(saturating, n)} "
            f"| {_fmt(singular[(name,)][1][0][0])}, n = {n} | {miss} |"
        )
    return lines


def _per_kind(title: str, kinds: tuple[str, ...], schemes: list[str], cells: dict[tuple, str]) -> list[str]:
    """A table of one statistic per kind (rows) and scheme (columns)."""
    out = [title, "", "| kind | " + " | ".join(f"`{s}`" for s in schemes) + " |", "|---|" + "---|" * len(schemes)]
    for kind in kinds:
        out.append(f"| {kind} | " + " | ".join(cells.get((s, kind), "n/a") for s in schemes) + " |")
    return [*out, ""]


def _median_cells(query: StudyQuery, column: str) -> dict[tuple, str]:
    medians = query.quantiles(column, (PARTITION, "kind"), (0.5,))
    return {key: f"{_fmt(q[0][0])} (n {n})" for key, (n, q) in medians.items()}


def _share_cells(query: StudyQuery, column: str, digits: int) -> dict[tuple, str]:
    rows = query.rows(f"SELECT {PARTITION}, kind, count({column}), count_if({column} > 0) FROM rows GROUP BY ALL")
    return {(s, k): f"{100 * hit / n:.{digits}f}% (n {n})" for s, k, n, hit in rows if n}


def _kind_tables(query: StudyQuery, kinds: tuple[str, ...], schemes: list[str]) -> list[str]:
    ours = [s for s in schemes if SCHEMES[s].batchable]
    return [
        *_per_kind(
            "Median final translation error [m], all targets (reachable or not):",
            kinds,
            schemes,
            _median_cells(query, "final_translation_error_m"),
        ),
        *_per_kind("Median peak joint speed / its limit:", kinds, schemes, _median_cells(query, "peak_speed_fraction")),
        *_per_kind("Share of runs that saturate a joint:", kinds, schemes, _share_cells(query, "time_saturated_s", 1)),
        *_per_kind("Median time with sigma6 < epsilon [s]:", kinds, schemes, _median_cells(query, "time_singular_s")),
        *_per_kind(
            "Share of runs with an estimate miss (our controller):",
            kinds,
            ours,
            _share_cells(query, "estimate_misses", 2),
        ),
        *_per_kind(
            "Share of runs in which the fault gate tripped (zero increments commanded):",
            kinds,
            schemes,
            _share_cells(query, "faulted::INT", 2),
        ),
    ]


def _trajectory_table(query: StudyQuery, kinds: tuple[str, ...], schemes: list[str]) -> list[str]:
    reference = "dls-exact" if "dls-exact" in schemes else schemes[0]
    where = f"{PARTITION} = {_quote(reference)}"
    duration = query.quantiles("duration_s", ("kind",), (0.5,), where)
    sigma = query.quantiles("min_sigma6", ("kind",), (0.5,), where)
    extra = {
        r[0]: r[1:]
        for r in query.rows(
            f"SELECT kind, count(*), avg(target_reachable::INT), max(min_sigma6) FROM rows WHERE {where} GROUP BY kind"
        )
    }
    lines = [
        f"| kind | runs | target reachable | duration [s]: median | min sigma6 along the run (`{reference}`): median "
        "| max |",
        "|---|---|---|---|---|---|",
    ]
    for kind in kinds:
        if kind not in extra:
            continue
        n, reachable, largest = extra[kind]
        lines.append(
            f"| {kind} | {n} | {100 * reachable:.0f}% | {_fmt(duration[(kind,)][1][0][0])} "
            f"| {_fmt(sigma[(kind,)][1][0][0])} | {_fmt(largest)} |"
        )
    return lines


#: Each scheme's line in the figures: a dash pattern and width of its own, so that where two lie on each other
#: both show.
_DASHES = [(None, None), (6, 2), (2, 2), (8, 2, 2, 2), (4, 4), (1, 1), (10, 3), (3, 1, 1, 1), (5, 1), (2, 4)]


def _line_style(i: int) -> dict:
    dashes = _DASHES[i % len(_DASHES)]
    style: dict = {"lw": 2.6 - 0.18 * (i % 10)}
    if dashes != (None, None):
        style["dashes"] = dashes
    return style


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


def _plot_ecdf(query: StudyQuery, schemes: list[str], path: Path) -> None:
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
    palette = plt.get_cmap("tab20")

    def colours(i: int):  # the dark tones first, then the light ones: no two schemes alike up to 20
        return palette((2 * i) % 20 + (2 * i) // 20 % 2)

    for ax, (name, label, where, log) in zip(axes.ravel(), panels, strict=True):
        for i, scheme in enumerate(schemes):
            x, share = _ecdf_points(
                query, name, f"{PARTITION} = {_quote(scheme)} AND {where}", name == "time_saturated_s"
            )
            if len(x) == 0:
                continue
            if log:
                x = np.maximum(x, 1e-9)
            tag = f"{scheme} (n {len(x) if len(x) < ECDF_POINTS else 'many'})"
            if len(x) < 20:  # a few runs (the Diagram subsample): points, not a curve
                ax.plot(x, share, ls="none", marker="os^vD<>ph*"[i % 10], ms=6, color=colours(i), label=tag)
            else:
                ax.step(x, share, where="post", color=colours(i), label=scheme, **_line_style(i))
        ax.set_xlabel(label)
        ax.set_ylabel("share of runs")
        if log:
            ax.set_xscale("log")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, ncol=2)
    fig.suptitle(
        "Empirical distribution functions, all kinds (each scheme its own dash pattern; few runs: points)", fontsize=11
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _plot_kinds(query: StudyQuery, kinds: tuple[str, ...], schemes: list[str], path: Path) -> None:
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


def _schema_lines(schema: pa.Schema) -> list[str]:
    lines = ["| column | type | meaning |", "|---|---|---|"]
    for f in schema:
        lines.append(f"| `{f.name}` | {f.type} | {table_cell(f.metadata[b'description'].decode())} |")
    return lines


def study_markdown(query: StudyQuery, spec: StudySpec, executions: list[dict], command: str) -> str:
    """The report of a finished study; ``command`` is the command line that ran it."""
    p = spec.parameters
    schemes = _schemes(query)
    rows = query.count()
    runs = query.rows("SELECT count(DISTINCT run) FROM rows")[0][0]
    sampled_rows = query.count("engine = 'diagram'")
    sampled_runs = query.rows("SELECT count(DISTINCT run) FROM rows WHERE engine = 'diagram'")[0][0]
    lines = [
        "# Monte Carlo singularity study",
        "",
        f"Generated by `{command}`.",
        "",
        f"* {runs} runs of the {study_model(spec).name} with the batch engine, each with {len(spec.batch_schemes)} "
        "schemes "
        f"({', '.join(f'`{s}`' for s in spec.batch_schemes)}): {rows - sampled_rows} simulations.",
        f"* Through the Drake Diagram, one run in {spec.diagram_every} ({sampled_runs} runs: every "
        f"{spec.diagram_every}th block of {len(spec.kinds)} runs, one of each kind) also with "
        f"{', '.join(f'`{s}`' for s in spec.diagram_schemes) or 'no scheme'}: {sampled_rows} simulations.",
        f"* Parameters: epsilon {p.epsilon:g}, lambda_max {p.lambda_max:g}, w_min {p.w_min:g}, "
        f"feedback gain {p.feedback_gain:g} 1/s, gain shaping {p.gain_shaping}, control period "
        f"{CONTROL_PERIOD_S * 1e3:g} ms; seed {spec.seed}, {spec.chunks} chunks of {spec.chunk_size} runs; run r "
        "draws from its own generator, `default_rng([seed, r])`, whatever the chunk size.",
    ]
    left_out = [name for name in DIAGRAM_SCHEMES if name not in spec.diagram_schemes]
    if spec.diagram_every and spec.robot is None and left_out:
        lines.append(
            f"* Left out of the Diagram subsample, their libraries not loadable where the study started: "
            f"{', '.join(f'`{name}`' for name in left_out)}."
        )
    lines.append(f"* Invocations: {len(executions)}; the study's {spec.chunks} chunks were computed by these:")
    for e in executions:
        lines.append(f"  * {_invocation_line(e)}")
    lines += [
        "",
        "## Trajectories",
        "",
        *_trajectory_text(spec),
        "",
        *_trajectory_table(query, spec.kinds, schemes),
        "",
        "## By scheme",
        "",
        f"Medians and {round(100 * TAIL)}th percentiles, each with its {round(100 * CONFIDENCE)}% confidence "
        "interval in brackets and its n. A quantile is an order statistic: the p quantile of n values is the one "
        "of rank ceil(n p), so the median of an even n is the lower of the middle two (pandas and duckdb's "
        "`median` average them). The intervals are distribution-free, bounded by the order statistics of exact "
        "binomial ranks; a bound reads n/a where n is too small for the level (the 99th percentile's upper bound "
        f"needs n >= {_smallest_n(TAIL)}). Shares come with Wilson intervals.",
        "",
        *_scheme_table(query, schemes),
        "",
        f"![ECDFs]({FIGURE_ECDF})",
        "",
        "## By singularity kind",
        "",
        *_kind_tables(query, spec.kinds, schemes),
        "",
        f"![by kind]({FIGURE_KINDS})",
        "",
        f"## The dataset: `{DATASET_DIR}`",
        "",
        f"A Hive-partitioned Parquet dataset, a folder per scheme (`{PARTITION}=NAME`), a file per chunk and "
        f"scheme, one row per run and scheme ({rows} rows here); its `_common_metadata` and every file hold the "
        "study and the provenance (package and library versions, commit, time) in their key-value metadata:",
        "",
        *_schema_lines(SCHEMA),
        "",
        f"## The runs: `{RUNS_DIR}`",
        "",
        f"What each run is, once whatever the schemes: a file per chunk (`{RUNS_DIR}/000000/chunk-000000.parquet`), "
        f"one row per run ({runs} rows here), joined to the results by `run`:",
        "",
        *_schema_lines(RUNS_SCHEMA),
        "",
    ]
    return "\n".join(lines)


def _invocation_line(e: dict) -> str:
    """One invocation of ``DIR/executions.json`` in words: its command, what it computed, where and how fast."""
    command = f"`{e['command']}`" if e.get("command") else "an invocation"
    status = e.get("status", "complete")
    done = f"{e['chunks_run']} chunks ({e['runs_run']} runs)"
    if status != "complete" or e.get("wall_s") is None:
        return f"{command}, {status}: {done} recorded."
    rate = e["runs_run"] / e["wall_s"] if e["wall_s"] > 0 else 0.0
    return (
        f"{command}: {done} {e['where']} on {e['cpu']}, {e['cores']} cores, in {e['wall_s']:.1f} s after "
        f"{e['startup_s']:.1f} s of start: {rate:.1f} runs/s."
    )


def _trajectory_text(spec: StudySpec) -> list[str]:
    """How the runs were drawn, with the constants of the code that drew them."""
    common = (
        f"the duration is drawn from {', '.join(f'{d:g}' for d in DURATION_GRID_S)} s among those that keep the "
        f"exact solution's mean joint speeds under {MEAN_SPEED_FRACTION:g} of the limits, with blends of "
        f"{BLEND_FRACTION:g} of the duration."
    )
    line = (
        f"Each run is a straight line of half-length {HALF_LENGTH_M[0]:g} to {HALF_LENGTH_M[1]:g} m through the "
        "end-effector position of a configuration q_s of its kind, at the orientation of q_s"
    )
    if spec.robot is None:
        elbow = elbow_singular_q3()
        return [
            f"{line}, starting from the inverse kinematics on the branch of q_s; q_s and the start keep "
            f"{RANGE_MARGIN_RAD:g} rad from the joint ranges; {common}  `reach` holds joint 3 at its upper limit "
            f"({IRB2000.q_max_rad[2]:g} rad); the elbow's kinematic singularities, q3 = "
            f"{', '.join(f'{x:.3f}' for x in elbow)} rad, lie outside its range."
        ]
    return [
        f"The arm: `{spec.robot['model']}`, from `{spec.robot['base_frame']}` to `{spec.robot['end_effector_frame']}`, "
        "through MultibodyPlant.",
        "",
        f"{line}; the start and the end are followed from q_s along the line ({IK_SUBSTEPS} steps of damped Newton "
        f"iterations), so they lie on its branch; q_s and the start keep {RANGE_MARGIN_RAD:g} rad from the joint "
        f"ranges; {common}  `wrist`, `elbow`, `shoulder`: a configuration of that kind of singularity alone, where "
        f"sigma6 of J plus the kind's measure is below {SINGULAR_SIGMA:g} and the other kinds' measures are at least "
        f"{KIND_SEPARATION:g} (wrist: the smallest singular value of the last three joints' axes; elbow: of the "
        "velocities of the first wrist axis by the two joints before it; shoulder: the third singular value of the "
        "velocities of the wrist point by every joint before the last two; the last two over their largest "
        f"column), found by {SEARCH_SWEEPS} sweeps of a search over each joint in turn ({SEARCH_POINTS} values "
        f"within +-{SEARCH_SPAN_RAD:g} rad, the span halved each sweep), the line orthogonal to the translation "
        "part of J's lost output direction; `range limit`: one joint at a range limit, the line where that joint "
        "alone would move the end effector past it; `free`: a uniform configuration and direction; neither of the "
        f"last two comes within epsilon of sigma6 = 0 at q_s, the start or the end. {_kinds_sentence(spec)} "
        "The target is reachable when the line could be followed to its end "
        "within the ranges.",
    ]


def _kinds_sentence(spec: StudySpec) -> str:
    """Which singular kinds the arm's runs pass through, and which it was found not to have."""
    lacking = lacking_kinds(spec.kinds)
    if not lacking:
        return "The arm has every kind; the runs take them in turn."
    return (
        f"No {' or '.join(f'`{kind}`' for kind in lacking)} configuration was found within the joint ranges in "
        f"{KIND_PROBE_DRAWS} draws when the study started, so the runs take "
        f"{', '.join(f'`{kind}`' for kind in spec.kinds)} in turn."
    )


def _smallest_n(p: float) -> int:
    """The smallest n for which the ``p`` quantile's interval has an upper bound."""
    n = 1
    while quantile_ranks(n, p)[2] is None:
        n += 1
    return n


def study_writers(out_dir: Path, spec: StudySpec, executions: list[dict], command: str) -> dict[str, Writer]:
    """Writers of ``study.md`` and its figures, by path relative to the output (or documents) folder, computed
    from the dataset of ``spec`` in ``out_dir`` when they are first called."""
    files = dataset_files(out_dir, spec)
    computed: dict = {}

    def query() -> StudyQuery:
        if "query" not in computed:
            scratch = tempfile.TemporaryDirectory(prefix="irb-drake-report-")
            computed["scratch"] = scratch
            computed["query"] = StudyQuery(files, Path(scratch.name))
        return computed["query"]

    def text() -> str:
        if "text" not in computed:
            computed["text"] = study_markdown(query(), spec, executions, command)
        return computed["text"]

    return {
        REPORT: lambda path: Path(path).write_text(text(), encoding="utf-8"),
        FIGURE_ECDF: lambda path: _plot_ecdf(query(), _schemes(query()), Path(path)),
        FIGURE_KINDS: lambda path: _plot_kinds(query(), spec.kinds, _schemes(query()), Path(path)),
    }
