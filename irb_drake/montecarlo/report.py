"""``study.md``: its tables and text, from the study's dataset read with duckdb in bounded memory
(:mod:`~irb_drake.montecarlo.study_query`), its statistics (:mod:`~irb_drake.montecarlo.statistics`) and its
figures (:mod:`~irb_drake.montecarlo.study_figures`).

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

import math
import tempfile
from pathlib import Path

import pyarrow as pa

from irb_drake.io.outputs import Writer
from irb_drake.io.report_template import render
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
from irb_drake.montecarlo.dataset import DATASET_DIR, RUNS_DIR, dataset_files
from irb_drake.montecarlo.dataset_schema import PARTITION, RUNS_SCHEMA, SCHEMA
from irb_drake.montecarlo.statistics import CONFIDENCE, TAIL, quantile_ranks, rate_interval
from irb_drake.montecarlo.study_figures import FIGURE_ECDF, FIGURE_KINDS, plot_ecdf, plot_kinds
from irb_drake.montecarlo.study_query import StudyQuery, sql_literal
from irb_drake.montecarlo.study_spec import StudySpec
from irb_drake.montecarlo.trajectories import (
    BLEND_FRACTION,
    DURATION_GRID_S,
    HALF_LENGTH_M,
    MEAN_SPEED_FRACTION,
    RANGE_MARGIN_RAD,
)
from irb_drake.schemes.catalog import SCHEMES
from irb_drake.studies.results_page import table_cell

REPORT = "study.md"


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
    where = f"{PARTITION} = {sql_literal(reference)}"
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


def _schema_lines(schema: pa.Schema) -> list[str]:
    lines = ["| column | type | meaning |", "|---|---|---|"]
    for f in schema:
        lines.append(f"| `{f.name}` | {f.type} | {table_cell(f.metadata[b'description'].decode())} |")
    return lines


def study_markdown(query: StudyQuery, spec: StudySpec, executions: list[dict], command: str) -> str:
    """The report of a finished study (the template ``irb_drake/io/templates/study.md``); ``command`` is the
    command line that ran it."""
    schemes = _schemes(query)
    return render(
        "study.md",
        command=command,
        summary_items="\n".join(_summary_items(query, spec, executions)),
        trajectories="\n".join(_trajectory_text(spec)),
        trajectory_table="\n".join(_trajectory_table(query, spec.kinds, schemes)),
        tail_percent=round(100 * TAIL),
        confidence_percent=round(100 * CONFIDENCE),
        smallest_tail_n=_smallest_n(TAIL),
        scheme_table="\n".join(_scheme_table(query, schemes)),
        figure_ecdf=FIGURE_ECDF,
        kind_tables="\n".join(_kind_tables(query, spec.kinds, schemes)),
        figure_kinds=FIGURE_KINDS,
        dataset_dir=DATASET_DIR,
        partition=PARTITION,
        rows=query.count(),
        dataset_schema="\n".join(_schema_lines(SCHEMA)),
        runs_dir=RUNS_DIR,
        runs=query.rows("SELECT count(DISTINCT run) FROM rows")[0][0],
        runs_schema="\n".join(_schema_lines(RUNS_SCHEMA)),
    )


def _summary_items(query: StudyQuery, spec: StudySpec, executions: list[dict]) -> list[str]:
    """What the study is, a list item each: its runs, schemes, parameters and the invocations that computed it."""
    p = spec.parameters
    rows = query.count()
    runs = query.rows("SELECT count(DISTINCT run) FROM rows")[0][0]
    sampled_rows = query.count("engine = 'diagram'")
    sampled_runs = query.rows("SELECT count(DISTINCT run) FROM rows WHERE engine = 'diagram'")[0][0]
    lines = [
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
    lines += [f"  * {_invocation_line(e)}" for e in executions]
    return lines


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
        FIGURE_ECDF: lambda path: plot_ecdf(query(), _schemes(query()), Path(path)),
        FIGURE_KINDS: lambda path: plot_kinds(query(), spec.kinds, _schemes(query()), Path(path)),
    }
