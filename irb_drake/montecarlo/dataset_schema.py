"""The study's Parquet schemas: a row per run and scheme (:data:`SCHEMA`, partitioned by :data:`PARTITION`), and a
row per run of what the run is (:data:`RUNS_SCHEMA`); each column with its type and description."""

from __future__ import annotations

from typing import NamedTuple

import pyarrow as pa

from irb_drake.montecarlo.metrics import COUNT_METRICS, ESTIMATE_METRICS, FLAG_METRICS, RUN_METRICS

#: The Hive partition key of the dataset's folders.
PARTITION = "scheme"


#: The order of a chunk's rows, and of the whole dataset when read.
ROW_ORDER = [("run", "ascending"), ("engine", "ascending"), ("scheme", "ascending")]


_STRING = pa.dictionary(pa.int32(), pa.string())


def _field(name: str, kind: pa.DataType, description: str, nullable: bool = False) -> pa.Field:
    return pa.field(name, kind, nullable=nullable, metadata={"description": description})


_METRIC_TYPES = {**dict.fromkeys(COUNT_METRICS, pa.int32()), **dict.fromkeys(FLAG_METRICS, pa.bool_())}


#: The columns that name a run, in both tables.
_RUN_KEYS = [
    _field("study_seed", pa.int64(), "the study's --seed"),
    _field("chunk", pa.int32(), "the chunk the run was computed in"),
    _field("run", pa.int64(), "global run index: the run draws from default_rng([seed, run])"),
]


#: The columns of the runs table's files: what each run is.
RUNS_SCHEMA = pa.schema(
    [
        *_RUN_KEYS,
        _field("q0_rad", pa.list_(pa.float64()), "start joint angles, joints 1..n [rad]"),
        _field("dp_m", pa.list_(pa.float64(), 3), "end-effector displacement of the line, base frame [m]"),
        _field("q_singular_rad", pa.list_(pa.float64()), "the singular configuration passed halfway [rad]"),
    ]
)


#: The columns of each results file: everything but the partition key.
FILE_SCHEMA = pa.schema(
    [
        *_RUN_KEYS,
        _field("engine", _STRING, '"batch" (the compiled batch engine) or "diagram" (a Drake Diagram)'),
        _field("kind", _STRING, "the singular configuration the line passes through"),
        _field("target_reachable", pa.bool_(), "the line's end pose is reachable within the joint ranges"),
        _field("duration_s", pa.float64(), "duration of the move [s]"),
        _field("blend_s", pa.float64(), "blend time of the move [s]"),
        _field("epsilon", pa.float64(), "ik.epsilon (null: the scheme has none)", True),
        _field("lambda_max", pa.float64(), "ik.lambda_max as the scheme runs it (null: the scheme has none)", True),
        _field("w_min", pa.float64(), "ik.w_min (null: the scheme does not weight)", True),
        _field("feedback_gain_1_s", pa.float64(), "ik.feedback_gain [1/s]"),
        *(_field(name, _METRIC_TYPES.get(name, pa.float64()), text) for name, text in RUN_METRICS.items()),
        *(
            _field(name, _METRIC_TYPES.get(name, pa.float64()), text + " (null: not our controller)", True)
            for name, text in ESTIMATE_METRICS.items()
        ),
    ]
)


#: The chunk files' schemas as written: the columns' descriptions are in ``_common_metadata`` only, once.
BARE_FILE_SCHEMA = pa.schema([f.remove_metadata() for f in FILE_SCHEMA])


BARE_RUNS_SCHEMA = pa.schema([f.remove_metadata() for f in RUNS_SCHEMA])


#: The dataset as read: the files' columns and the scheme, from the folders' names.
SCHEMA = pa.schema([*FILE_SCHEMA, _field(PARTITION, _STRING, "the scheme (the names of irb-drake compare)")])


#: The same with plain strings for the dictionary-typed ones (what Arrow sorts and builds from Python lists).
PLAIN_SCHEMA = pa.schema([f.with_type(f.type.value_type) if pa.types.is_dictionary(f.type) else f for f in SCHEMA])


#: The results' ``_common_metadata``: :data:`SCHEMA` with the partition key a plain string, as a Hive partitioning
#: reads it from the folders' names, so that the file serves as ``schema=`` of ``pyarrow.dataset.dataset(DIR,
#: partitioning="hive", schema=...)`` (a dictionary-typed partition key would need its dictionary given).
COMMON_SCHEMA = pa.schema([f.with_type(pa.string()) if f.name == PARTITION else f for f in SCHEMA])


def sorted_rows(table: pa.Table) -> pa.Table:
    """``table`` (of :data:`SCHEMA`'s columns) in :data:`ROW_ORDER`, in :data:`SCHEMA`."""
    return table.select(SCHEMA.names).cast(PLAIN_SCHEMA).sort_by(ROW_ORDER).cast(SCHEMA)


class ChunkTables(NamedTuple):
    """A chunk's two tables: its ``results`` (:data:`SCHEMA`, a row per run and scheme) and its ``runs``
    (:data:`RUNS_SCHEMA`, a row per run)."""

    results: pa.Table
    runs: pa.Table
