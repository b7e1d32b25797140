"""The study's Parquet dataset: its schema, its chunk files and the manifest that names the study.

``DIR/results.parquet`` is a dataset folder holding one file per chunk,
``chunk-NNNNNN.parquet``, each written beside its place and renamed into it,
so a file present is a complete chunk.  ``DIR/study.json`` (the manifest)
holds the :class:`StudySpec`; a study is resumed only into a folder whose
manifest is the same study, so chunks of different studies never mix.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from irb_drake.errors import InputError, quote
from irb_drake.io.outputs import write_file
from irb_drake.io.parameters import IKParameters
from irb_drake.studies.monte_carlo.metrics import ESTIMATE_METRICS, RUN_METRICS
from irb_drake.studies.monte_carlo.trajectories import SINGULARITY_KINDS

#: Raised when the dataset's layout or meaning changes; a folder of another version is not resumed.
SCHEMA_VERSION = 2
DATASET_DIR = "results.parquet"
#: The order of a chunk's rows, and of the whole dataset when read.
ROW_ORDER = [("run", "ascending"), ("engine", "ascending"), ("scheme", "ascending")]
MANIFEST = "study.json"
EXECUTIONS = "executions.json"


def _field(name: str, kind: pa.DataType, description: str, nullable: bool = False) -> pa.Field:
    return pa.field(name, kind, nullable=nullable, metadata={"description": description})


#: One row per run and scheme.
SCHEMA = pa.schema(
    [
        _field("study_seed", pa.int64(), "the study's --seed"),
        _field("chunk", pa.int32(), "the chunk the run was drawn in"),
        _field("run", pa.int64(), "global run index, chunk * chunk_size + position in the chunk"),
        _field("scheme", pa.string(), "the scheme (the names of irb-drake compare)"),
        _field("engine", pa.string(), '"batch" (the compiled batch engine) or "diagram" (a Drake Diagram)'),
        _field("kind", pa.string(), "the singular configuration the line passes through"),
        _field("target_reachable", pa.bool_(), "the line's end pose is reachable within the joint ranges"),
        _field("duration_s", pa.float64(), "duration of the move [s]"),
        _field("blend_s", pa.float64(), "blend time of the move [s]"),
        _field("q0_rad", pa.list_(pa.float64(), 6), "start joint angles, joints 1..6 [rad]"),
        _field("dp_m", pa.list_(pa.float64(), 3), "end-effector displacement of the line, base frame [m]"),
        _field("q_singular_rad", pa.list_(pa.float64(), 6), "the singular configuration passed halfway [rad]"),
        _field("epsilon", pa.float64(), "ik.epsilon"),
        _field("lambda_max", pa.float64(), "ik.lambda_max of the case (the scheme may change it)"),
        _field("w_min", pa.float64(), "ik.w_min"),
        _field("feedback_gain_1_s", pa.float64(), "ik.feedback_gain [1/s]"),
        *(_field(name, pa.float64(), text) for name, text in RUN_METRICS.items()),
        *(
            _field(name, pa.float64(), text + " (null: not our controller)", True)
            for name, text in ESTIMATE_METRICS.items()
        ),
    ]
)


@dataclass(frozen=True)
class StudySpec:
    """Everything a study's results depend on.  Each chunk is a pure function of it and its index."""

    seed: int
    runs: int
    chunk_size: int
    parameters: IKParameters = field(default_factory=IKParameters)
    batch_schemes: tuple[str, ...] = ()
    diagram_schemes: tuple[str, ...] = ()
    diagram_every: int = 100
    """One run in this many also runs through the Diagram with ``diagram_schemes``: every ``diagram_every``th
    block of consecutive runs, one of each kind (:meth:`through_diagram`); 0: none."""

    def through_diagram(self, run: int) -> bool:
        """Whether run ``run`` belongs to the Diagram subsample (which holds every kind equally)."""
        return bool(self.diagram_every) and (run // len(SINGULARITY_KINDS)) % self.diagram_every == 0

    @property
    def chunks(self) -> int:
        return math.ceil(self.runs / self.chunk_size)

    def chunk_runs(self, chunk: int) -> int:
        """How many runs chunk ``chunk`` holds (the last may be short)."""
        return min(self.chunk_size, self.runs - chunk * self.chunk_size)

    def to_json(self) -> dict:
        return {"schema_version": SCHEMA_VERSION, **asdict(self)}

    @classmethod
    def from_json(cls, data: dict) -> StudySpec:
        data = dict(data)
        data.pop("schema_version", None)
        data["parameters"] = IKParameters(**data["parameters"])
        for name in ("batch_schemes", "diagram_schemes"):
            data[name] = tuple(data[name])
        return cls(**data)


def chunk_path(out_dir: Path, chunk: int) -> Path:
    return Path(out_dir) / DATASET_DIR / f"chunk-{chunk:06d}.parquet"


def completed_chunks(out_dir: Path) -> set[int]:
    """The chunks whose files are in the dataset (each file is complete: it was renamed in whole)."""
    folder = Path(out_dir) / DATASET_DIR
    if not folder.is_dir():
        return set()
    return {int(p.stem.split("-")[1]) for p in folder.glob("chunk-*.parquet")}


def write_chunk(out_dir: Path, chunk: int, table: pa.Table) -> Path:
    """Write one chunk's table into the dataset, beside its place first."""
    path = chunk_path(out_dir, chunk)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_file(path, lambda target: pq.write_table(table, target))


def write_manifest(out_dir: Path, spec: StudySpec) -> Path:
    text = json.dumps(spec.to_json(), indent=2) + "\n"
    return write_file(Path(out_dir) / MANIFEST, lambda target: Path(target).write_text(text, encoding="utf-8"))


def read_manifest(out_dir: Path) -> StudySpec:
    path = Path(out_dir) / MANIFEST
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise InputError("--resume", f"{quote(str(path))} is not a study manifest: {err}") from None
    if data.get("schema_version") != SCHEMA_VERSION:
        raise InputError("--resume", f"{quote(str(path))} is of dataset version {data.get('schema_version')!r}")
    return StudySpec.from_json(data)


def read_results(out_dir: Path) -> pa.Table:
    """The whole dataset, sorted by run and scheme (the same table whatever order the chunks were written in)."""
    table = ds.dataset(Path(out_dir) / DATASET_DIR, format="parquet", schema=SCHEMA).to_table()
    return table.sort_by(ROW_ORDER)


def record_execution(out_dir: Path, execution, machine: dict) -> list[dict]:
    """Add one invocation's :class:`.execution.ExecutionReport` to ``DIR/executions.json``; return them all."""
    path = Path(out_dir) / EXECUTIONS
    records = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else []
    records.append({**asdict(execution), "cpu": machine["cpu"], "cores": machine["cores"]})
    text = json.dumps(records, indent=2) + "\n"
    write_file(path, lambda target: Path(target).write_text(text, encoding="utf-8"))
    return records
