"""One chunk of the study: draw its trajectories, run every scheme on them, measure, tabulate.

:func:`run_chunk` is a pure function of (spec, chunk index): run r draws
from ``default_rng([seed, r])`` (:mod:`.trajectories`), the batch engine's
runs are bitwise independent of the other runs and of the thread count, and
the Diagram runs are deterministic, so a chunk's tables are the same on any
worker, in any order, and when recomputed after a worker is lost.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable

import numpy as np
import pyarrow as pa

from irb_drake.io.cases import step_count
from irb_drake.loop.batch import simulate_batch
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.montecarlo.arm_trajectories import StudyArm
from irb_drake.montecarlo.dataset_schema import PLAIN_SCHEMA, RUNS_SCHEMA, SCHEMA, ChunkTables, sorted_rows
from irb_drake.montecarlo.metrics import COUNT_METRICS, FLAG_METRICS, run_metrics
from irb_drake.montecarlo.study_spec import StudySpec
from irb_drake.montecarlo.trajectories import StudyTrajectory, draw_chunk
from irb_drake.schemes.catalog import SCHEMES
from irb_drake.studies.compare import simulate_scheme

#: What the batch engine records for the metrics (and the wrist weight for the weighted schemes).
_BATCH_RECORD = (
    "q",
    "qdot",
    "speed_saturated",
    "range_clamped",
    "p_desired",
    "sigma_estimates",
    "estimate_crossing",
    "fault",
)


def _stack(logs: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    return {name: np.stack([one[name] for one in logs]) for name in logs[0] if name != "t"}


#: The dataset's columns of the case's parameters, by ``IKParameters`` field.
_PARAMETER_COLUMNS = {
    "epsilon": "epsilon",
    "lambda_max": "lambda_max",
    "w_min": "w_min",
    "feedback_gain": "feedback_gain_1_s",
}


def _rows(spec: StudySpec, chunk: int, scheme: str, engine: str, runs: list[StudyTrajectory], metrics: dict) -> dict:
    entry = SCHEMES[scheme]
    params = entry.parameters(spec.parameters) if entry.batchable else spec.parameters
    read = entry.parameters_read(spec.parameters)
    count = len(runs)
    rows = {
        "study_seed": [spec.seed] * count,
        "chunk": [chunk] * count,
        "run": [t.run for t in runs],
        "scheme": [scheme] * count,
        "engine": [engine] * count,
        "kind": [t.kind for t in runs],
        "target_reachable": [t.target_reachable for t in runs],
        "duration_s": [t.case.duration for t in runs],
        "blend_s": [t.case.blend for t in runs],
    }
    for name, column in _PARAMETER_COLUMNS.items():
        rows[column] = [getattr(params, name) if name in read else None] * count
    for name, values in metrics.items():
        values = np.asarray(values, dtype=float)
        if name in COUNT_METRICS or name in FLAG_METRICS:  # NaN: not our controller; stored as null
            kind = bool if name in FLAG_METRICS else int
            rows[name] = [None if np.isnan(v) else kind(v) for v in values]
        else:
            rows[name] = values
    return rows


def study_model(spec: StudySpec) -> KinematicModel:
    """The arm of the study: the IRb 2000's closed form, or its ``[robot]`` table's through MultibodyPlant."""
    robot = spec.robot_spec()
    if robot is None:
        return IRB2000_KINEMATICS
    from irb_drake.model.plant_kinematics import robot_model  # MultibodyPlant: only an arm's study needs it

    return robot_model(robot)


def _batch_rows(
    spec: StudySpec, chunk: int, scheme: str, runs: list[StudyTrajectory], period_s: float, model: KinematicModel
) -> dict:
    params = SCHEMES[scheme].parameters(spec.parameters)
    weighted = params.scheme == "wdls"
    record = _BATCH_RECORD + (("wrist_weight",) if weighted else ())
    result = simulate_batch([t.case for t in runs], record=record, period_s=period_s, model=model, parameters=params)
    metrics = run_metrics(result.logs, params.epsilon, period_s, weighted, model)
    return _rows(spec, chunk, scheme, "batch", runs, metrics)


def _diagram_rows(spec: StudySpec, chunk: int, scheme: str, runs: list[StudyTrajectory], period_s: float) -> dict:
    logs = _stack([simulate_scheme(t.case, SCHEMES[scheme], period_s=period_s) for t in runs])
    metrics = run_metrics(logs, spec.parameters.epsilon, period_s)
    return _rows(spec, chunk, scheme, "diagram", runs, metrics)


def _runs_table(spec: StudySpec, chunk: int, runs: list[StudyTrajectory]) -> pa.Table:
    """What the runs of a chunk are, a row each, in :data:`RUNS_SCHEMA`."""
    columns = {
        "study_seed": [spec.seed] * len(runs),
        "chunk": [chunk] * len(runs),
        "run": [t.run for t in runs],
        "q0_rad": [list(t.case.q0) for t in runs],
        "dp_m": [list(t.case.dp) for t in runs],
        "q_singular_rad": [t.q_singular_rad.tolist() for t in runs],
    }
    return pa.table(columns, schema=RUNS_SCHEMA)


def run_chunk(
    spec: StudySpec, chunk: int, *, period_s: float = CONTROL_PERIOD_S, progress: Callable[[float], None] | None = None
) -> ChunkTables:
    """The tables of chunk ``chunk``: its results (every run of the chunk with every scheme) and its runs, in the
    dataset's schemas.  ``progress(runs)``, if given, is called as parts of the chunk finish, with the runs' share
    they stand for."""
    robot = spec.robot_spec()
    model = study_model(spec)
    arm = None if robot is None else StudyArm(model, robot, spec.kinds)
    trajectories = draw_chunk(spec.seed, chunk, spec.chunk_size, spec.parameters, spec.chunk_runs(chunk), arm)
    by_length: dict[int, list[StudyTrajectory]] = defaultdict(list)
    for t in trajectories:
        by_length[step_count(t.case.duration, period_s)].append(t)
    parts = []
    share = 1.0 / max(1, len(spec.batch_schemes) + len(spec.diagram_schemes))
    for scheme in spec.batch_schemes:
        for length in sorted(by_length):
            parts.append(_batch_rows(spec, chunk, scheme, by_length[length], period_s, model))
            if progress is not None:
                progress(share * len(by_length[length]))
    for scheme in spec.diagram_schemes:
        for length in sorted(by_length):
            sampled = [t for t in by_length[length] if spec.through_diagram(t.run)]
            if sampled:
                parts.append(_diagram_rows(spec, chunk, scheme, sampled, period_s))
            if progress is not None:
                progress(share * len(by_length[length]))
    columns: dict[str, list] = {name: [] for name in SCHEMA.names}
    for part in parts:
        for name in columns:
            columns[name].extend(list(part[name]))
    # NaN marks the estimate metrics of schemes that have no estimates: stored as null (from_pandas=True)
    table = pa.table(
        {
            name: pa.array(values, type=PLAIN_SCHEMA.field(name).type, from_pandas=True)
            for name, values in columns.items()
        }
    )
    return ChunkTables(sorted_rows(table), _runs_table(spec, chunk, trajectories))
