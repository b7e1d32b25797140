"""What a study is: :class:`StudySpec`, everything its results depend on (each chunk is a pure function of it and
its index), as the manifest ``DIR/study.json`` holds it."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

from irb_drake.build import build_identity
from irb_drake.io.parameters import IKParameters
from irb_drake.io.robot_spec import RobotSpec
from irb_drake.montecarlo.arm_trajectories import ARM_KINDS
from irb_drake.montecarlo.trajectories import SINGULARITY_KINDS

#: Raised when the dataset's layout or meaning changes; a folder of another version is not resumed.
SCHEMA_VERSION = 6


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
    robot: dict | None = None
    """The arm's ``[robot]`` table (its paths absolute); None: the IRb 2000."""
    arm_kinds: tuple[str, ...] = ()
    """The arm's kinds, those of :data:`.arm_trajectories.ARM_KINDS` it has, found when the study was made
    (:func:`.arm_trajectories.arm_kinds`); empty for the IRb 2000."""

    @property
    def kinds(self) -> tuple[str, ...]:
        """What the runs pass through, in turn: the IRb 2000's singular sets, or the arm's kinds."""
        return SINGULARITY_KINDS if self.robot is None else self.arm_kinds

    def robot_spec(self) -> RobotSpec | None:
        return None if self.robot is None else RobotSpec.from_table(self.robot, Path("/"))

    def through_diagram(self, run: int) -> bool:
        """Whether run ``run`` belongs to the Diagram subsample (which holds every kind equally)."""
        return bool(self.diagram_every) and (run // len(self.kinds)) % self.diagram_every == 0

    @property
    def chunks(self) -> int:
        return math.ceil(self.runs / self.chunk_size)

    def chunk_runs(self, chunk: int) -> int:
        """How many runs chunk ``chunk`` holds (the last may be short)."""
        return min(self.chunk_size, self.runs - chunk * self.chunk_size)

    def chunk_files(self, chunk: int) -> dict[str, int]:
        """The files of chunk ``chunk``: its row count by scheme.  Each batch scheme runs every run of the chunk;
        each Diagram scheme the chunk's runs of the Diagram subsample, and has no file where there are none."""
        first = chunk * self.chunk_size
        sampled = sum(self.through_diagram(run) for run in range(first, first + self.chunk_runs(chunk)))
        files = dict.fromkeys(self.batch_schemes, self.chunk_runs(chunk))
        if sampled:
            files.update(dict.fromkeys(self.diagram_schemes, sampled))
        return files

    def chunk_rows(self, chunk: int) -> int:
        """How many rows chunk ``chunk`` holds, over its files."""
        return sum(self.chunk_files(chunk).values())

    def to_json(self) -> dict:
        return {"schema_version": SCHEMA_VERSION, **asdict(self)}

    def identity(self) -> str:
        """A digest of everything the study's rows depend on: the specification, the dataset's version and the
        package's build (part of the names of its Dask tasks, so two studies never share a result)."""
        text = json.dumps({**self.to_json(), "build": build_identity()}, sort_keys=True)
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
        for name in ("batch_schemes", "diagram_schemes", "arm_kinds"):
            data[name] = tuple(data.get(name, ()))
        if data.get("robot") is not None and not isinstance(data["robot"], dict):
            raise TypeError("robot must be a JSON object or null")
        kinds = data["arm_kinds"]
        if any(kind not in ARM_KINDS for kind in kinds) or bool(kinds) != (data.get("robot") is not None):
            raise ValueError(f"arm_kinds must name kinds of {list(ARM_KINDS)} for an arm, none for the IRb 2000")
        for name in ("seed", "runs", "chunk_size", "diagram_every"):
            if type(data[name]) is not int or data[name] < (1 if name in ("runs", "chunk_size") else 0):
                raise ValueError(f"{name} must be a whole number, got {data[name]!r}")
        return cls(**data)
