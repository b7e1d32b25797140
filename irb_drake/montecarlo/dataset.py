"""The study's Parquet dataset: its schema, its chunk files and the manifest that names the study.

``DIR/results.parquet`` is a dataset folder holding one file per chunk,
``chunk-NNNNNN.parquet``, each written beside its place and renamed into it,
so a file present is a complete chunk.  ``DIR/study.json`` (the manifest)
holds the :class:`StudySpec`; a study is resumed only into a folder whose
manifest is the same study, so chunks of different studies never mix.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field, fields
from fnmatch import fnmatchcase
from pathlib import Path

import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from irb_drake.errors import InputError, quote
from irb_drake.io.outputs import Writer, temporary_pattern, text_writer, tool_version, write_file
from irb_drake.io.parameters import IKParameters
from irb_drake.montecarlo.metrics import ESTIMATE_METRICS, RUN_METRICS
from irb_drake.montecarlo.trajectories import SINGULARITY_KINDS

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

    def chunk_rows(self, chunk: int) -> int:
        """How many rows chunk ``chunk``'s table holds: each run with each batch scheme, the Diagram subsample's
        runs with each Diagram scheme."""
        first = chunk * self.chunk_size
        sampled = sum(self.through_diagram(run) for run in range(first, first + self.chunk_runs(chunk)))
        return self.chunk_runs(chunk) * len(self.batch_schemes) + sampled * len(self.diagram_schemes)

    def to_json(self) -> dict:
        return {"schema_version": SCHEMA_VERSION, **asdict(self)}

    def identity(self) -> str:
        """A digest of everything the study's rows depend on: the specification, the dataset's version and the
        package's version (part of the names of its Dask tasks, so two studies never share a result)."""
        text = json.dumps({**self.to_json(), "package_version": tool_version()}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:20]

    @classmethod
    def from_json(cls, data: dict) -> StudySpec:
        """The study ``data`` describes; a TypeError, KeyError or ValueError where it does not describe one."""
        if not isinstance(data, dict):
            raise TypeError(f"a JSON object is expected, got {type(data).__name__}")
        data = dict(data)
        data.pop("schema_version", None)
        unknown = set(data) - {f.name for f in fields(cls)}
        if unknown:
            raise KeyError(f"unknown keys {sorted(unknown)}")
        if not isinstance(data.get("parameters"), dict):
            raise TypeError("parameters must be a JSON object")
        data["parameters"] = IKParameters(**data["parameters"])
        for name in ("batch_schemes", "diagram_schemes"):
            data[name] = tuple(data[name])
        for name in ("seed", "runs", "chunk_size", "diagram_every"):
            if type(data[name]) is not int or data[name] < (1 if name in ("runs", "chunk_size") else 0):
                raise ValueError(f"{name} must be a whole number, got {data[name]!r}")
        return cls(**data)


#: A chunk's file name, and the names :func:`irb_drake.io.outputs.write_file` writes it under first.
_CHUNK_FILE = re.compile(r"^chunk-(\d{6,})\.parquet$")
_CHUNK_TEMPORARY = temporary_pattern("chunk-*.parquet")


def chunk_path(out_dir: Path, chunk: int) -> Path:
    return Path(out_dir) / DATASET_DIR / f"chunk-{chunk:06d}.parquet"


def completed_chunks(out_dir: Path) -> set[int]:
    """The chunks whose files are in the dataset (each file is complete: it was renamed in whole)."""
    folder = Path(out_dir) / DATASET_DIR
    if not folder.is_dir():
        return set()
    return {int(m.group(1)) for p in folder.iterdir() if (m := _CHUNK_FILE.match(p.name))}


def pending_chunks(spec: StudySpec, done: set[int]) -> Iterator[int]:
    """The chunks of ``spec`` not in ``done``, in order, one at a time (a study may have 10^10 of them)."""
    return (chunk for chunk in range(spec.chunks) if chunk not in done)


def _chunk_problem(spec: StudySpec, path: Path, chunk: int) -> str | None:
    """What is wrong with a chunk's file, or None where it is the chunk's table."""
    try:
        metadata = pq.read_metadata(path)
        schema = metadata.schema.to_arrow_schema()
    except (OSError, pa.ArrowException) as err:
        return f"cannot be read ({str(err).splitlines()[0] if str(err) else type(err).__name__})"
    if not schema.equals(SCHEMA):
        return "has another schema"
    if metadata.num_rows != spec.chunk_rows(chunk):
        return f"has {metadata.num_rows} rows, not {spec.chunk_rows(chunk)}"
    return None


def check_dataset(out_dir: Path, spec: StudySpec) -> list[str]:
    """Make ``out_dir``'s dataset exactly chunks of ``spec`` before a resume; return what was done, a line each.

    Temporary files of an interrupted write are removed; a chunk file that
    cannot be read, or whose schema or row count is wrong, is removed so that
    it is computed again.  Any other file is refused (an :class:`InputError`):
    the dataset is the study, and nothing else.
    """
    folder = Path(out_dir) / DATASET_DIR
    if not folder.is_dir():
        return []
    notes, temporaries = [], 0
    for path in sorted(folder.iterdir()):
        match = _CHUNK_FILE.match(path.name)
        if fnmatchcase(path.name, _CHUNK_TEMPORARY) and path.is_file() and not path.is_symlink():
            path.unlink()
            temporaries += 1
        elif match and int(match.group(1)) < spec.chunks and path.is_file() and not path.is_symlink():
            problem = _chunk_problem(spec, path, int(match.group(1)))
            if problem is not None:
                path.unlink()
                notes.append(f"note: {path.name} {problem}: it is run again")
        else:
            raise InputError(
                "--resume", f"{quote(str(folder))} holds {quote(path.name)}, which is not a chunk of this study "
                f"(chunk-000000.parquet to chunk-{spec.chunks - 1:06d}.parquet): remove it",
            )  # fmt: skip
    if temporaries:
        plural = "s" * (temporaries > 1)
        notes.append(f"note: removed {temporaries} unfinished chunk file{plural} of an interrupted run")
    return notes


def write_chunk(out_dir: Path, chunk: int, table: pa.Table) -> Path:
    """Write one chunk's table into the dataset, beside its place first."""
    path = chunk_path(out_dir, chunk)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_file(path, lambda target: pq.write_table(table, target))


def manifest_writer(spec: StudySpec) -> Writer:
    """The writer of ``study.json``."""
    return text_writer(json.dumps(spec.to_json(), indent=2) + "\n")


def write_manifest(out_dir: Path, spec: StudySpec) -> Path:
    return write_file(Path(out_dir) / MANIFEST, manifest_writer(spec))


def read_manifest(out_dir: Path) -> StudySpec:
    path = Path(out_dir) / MANIFEST
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise InputError("--resume", f"{quote(str(path))} is not a study manifest: {err}") from None
    version = data.get("schema_version") if isinstance(data, dict) else None
    if version != SCHEMA_VERSION:
        raise InputError("--resume", f"{quote(str(path))} is of dataset version {quote(version)}, not {SCHEMA_VERSION}")
    try:
        return StudySpec.from_json(data)
    except (TypeError, KeyError, ValueError, InputError) as err:
        raise InputError("--resume", f"{quote(str(path))} is not a study manifest: {err}") from None


def read_results(out_dir: Path, spec: StudySpec | None = None) -> pa.Table:
    """The dataset, sorted by run and scheme (the same table whatever order the chunks were written in).

    With ``spec``, exactly its chunks are read (a missing one is an error); without, the chunk files present.
    """
    chunks = range(spec.chunks) if spec is not None else sorted(completed_chunks(out_dir))
    files = [str(chunk_path(out_dir, chunk)) for chunk in chunks]
    table = ds.dataset(files, format="parquet", schema=SCHEMA).to_table() if files else SCHEMA.empty_table()
    return table.sort_by(ROW_ORDER)


def read_executions(out_dir: Path) -> list[dict]:
    """The invocations recorded in ``DIR/executions.json`` (none where it is absent)."""
    path = Path(out_dir) / EXECUTIONS
    if not path.is_file():
        return []
    try:
        records = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise InputError("--resume", f"{quote(str(path))} is not a list of executions: {err}") from None
    if not isinstance(records, list) or not all(isinstance(r, dict) for r in records):
        raise InputError("--resume", f"{quote(str(path))} is not a list of executions")
    return records


def record_execution(out_dir: Path, execution, machine: dict) -> list[dict]:
    """Add one invocation's :class:`.execution.ExecutionReport` to ``DIR/executions.json``; return them all."""
    path = Path(out_dir) / EXECUTIONS
    records = read_executions(out_dir)
    records.append({**asdict(execution), "cpu": machine["cpu"], "cores": machine["cores"]})
    text = json.dumps(records, indent=2) + "\n"
    write_file(path, lambda target: Path(target).write_text(text, encoding="utf-8"))
    return records
