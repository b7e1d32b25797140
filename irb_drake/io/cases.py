"""Case studies: a start configuration, a Cartesian move and the IK parameters.

The six built-in cases are the paper's Section V experiments (``docs/method.md``, section 7).  Users write their
own as TOML (``docs/cli.md``, "Running case studies", has a case file with every field).  Every top-level field and
``ik.scheme`` are required; the other ``[ik]`` fields default to the values of
:class:`~irb_drake.io.parameters.IKParameters`.  Unknown fields are errors, so a misspelt key cannot be silently
ignored.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from irb_drake.control.faults import MAX_LINEAR_SPEED_M_S
from irb_drake.errors import InputError, field_name, quote
from irb_drake.io.parameters import IKParameters
from irb_drake.io.robot_spec import RobotSpec
from irb_drake.io.servo_spec import IDEAL_SERVO, ServoSpec
from irb_drake.io.toml_file import MAX_TOML_FILE_BYTES, read_toml_file
from irb_drake.io.validation import check_joint_positions, check_number, check_vector
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.motion.blended_line import cruise_speed_m_s

#: Longest case a file may ask for [s] (50,000 control periods).
MAX_DURATION_S = 600.0
#: Shortest blend [s]: below it the blend's acceleration 1/(tb (T - tb)) loses meaning (and overflows).
MIN_BLEND_S = 1e-3
#: Largest Cartesian increment per axis [m]; the arm reaches about 1.7 m.
MAX_INCREMENT_M = 10.0
#: Largest case file read [bytes]; a larger one is refused before it is parsed.
MAX_CASE_FILE_BYTES = MAX_TOML_FILE_BYTES
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")


@dataclass(frozen=True)
class Case:
    """One simulated experiment: start, move and controller."""

    name: str
    """Identifier, also used as a directory name: letters, digits, ``.``, ``_``, ``-``."""
    q0: tuple[float, ...]
    """Initial joint angles [rad], joints 1..6; inside the joint ranges."""
    dp: tuple[float, ...]
    """Position increment of the end effector [m], base frame."""
    duration: float
    """Total time T of the move [s]; the run lasts as long."""
    blend: float
    """Blend time tb of the parabolic segments [s], 0.001 s <= tb < T/2."""
    ik: IKParameters = field(default_factory=IKParameters)
    robot: RobotSpec | None = None
    """Another arm, from a URDF or SDF (the ``[robot]`` table); None: the IRb 2000."""
    servo: ServoSpec = IDEAL_SERVO
    """The plant's servo model (the ``[servo]`` table); default ideal."""

    def __post_init__(self):
        if not isinstance(self.name, str) or not _NAME.fullmatch(self.name):
            raise InputError("name", f"must be 1-64 letters, digits, '.', '_' or '-', got {quote(self.name)}")
        if self.robot is None:
            q0 = check_joint_positions("q0", self.q0)
        else:  # the arm's joint count and ranges are checked when its model is read (irb_drake.sim.simulation)
            if not isinstance(self.robot, RobotSpec):
                raise InputError("robot", f"must be a RobotSpec, got {type(self.robot).__name__}")
            count = len(self.q0) if isinstance(self.q0, list | tuple) and 1 <= len(self.q0) <= 64 else 6
            q0 = check_vector("q0", self.q0, count, unit="rad")
        dp = check_vector("dp", self.dp, 3, bound=MAX_INCREMENT_M, unit="m")
        duration = check_number(
            "duration", self.duration, minimum=0.0, exclusive_minimum=True, maximum=MAX_DURATION_S, unit="s"
        )
        blend = check_number("blend", self.blend, minimum=MIN_BLEND_S, unit="s")
        if duration <= 2.0 * blend:
            raise InputError("duration", f"must be > 2 * blend = {2 * blend:g} s, got {duration:g}")
        if duration < CONTROL_PERIOD_S:
            raise InputError("duration", f"must be at least one control period ({CONTROL_PERIOD_S} s)")
        if not isinstance(self.ik, IKParameters):
            raise InputError("ik", f"must be IKParameters, got {type(self.ik).__name__}")
        if not isinstance(self.servo, ServoSpec):
            raise InputError("servo", f"must be a ServoSpec, got {type(self.servo).__name__}")
        speed = cruise_speed_m_s(dp, duration, blend)
        if speed > MAX_LINEAR_SPEED_M_S:
            raise InputError(
                "dp",
                f"asks for a cruise speed of {speed:.3g} m/s (|dp| / (duration - blend)); the controller treats "
                f"desired speeds above {MAX_LINEAR_SPEED_M_S:g} m/s as a fault",
            )
        object.__setattr__(self, "q0", tuple(float(x) for x in q0))
        object.__setattr__(self, "dp", tuple(float(x) for x in dp))
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "blend", blend)

    def replace(self, **changes) -> Case:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """The case as the TOML file's fields."""
        return {
            "name": self.name,
            "q0": list(self.q0),
            "dp": list(self.dp),
            "duration": self.duration,
            "blend": self.blend,
            "ik": {k: v for k, v in dataclasses.asdict(self.ik).items() if v is not None},  # None: the default
            **({"robot": self.robot.to_table()} if self.robot is not None else {}),
            **({"servo": self.servo.to_table()} if self.servo != IDEAL_SERVO else {}),
        }


_Q0_T1 = (0.0, math.pi / 12, -math.pi / 2, 0.0, 0.15, 0.0)
#: Trajectory 1's start [rad]: 0.15 rad from the wrist singularity, the shoulder far away.
TRAJECTORY1_Q0_RAD = np.array(_Q0_T1)
_Q0_T2 = (0.0, 0.7893, -math.pi / 2, math.pi / 2, -0.05, 0.0)


def _trajectory1(name: str, **ik) -> Case:
    return Case(name, _Q0_T1, (0.18, 0.45, -0.45), 1.5, 0.2, IKParameters(epsilon=0.04, lambda_max=0.04, **ik))


def _trajectory2(name: str, **ik) -> Case:
    return Case(name, _Q0_T2, (0.1, 0.1, 0.0), 1.0, 0.15, IKParameters(epsilon=0.04, lambda_max=0.04, **ik))


#: The paper's Section V case studies.
BUILTIN_CASES: dict[str, Case] = {
    c.name: c
    for c in (
        _trajectory1("traj1-dls", scheme="dls"),
        _trajectory1("traj1-wdls", scheme="wdls", w_min=0.1),
        # Section V: "repeated with a feedback correction term according to (25) and (26) with K = diag(12...12)":
        # K = 12 I, not the shaped gain of eq. 27 (docs/method.md, section 6)
        _trajectory1("traj1-dls-fb", scheme="dls", feedback_gain=12.0, gain_shaping=False),
        _trajectory1("traj1-wdls-fb", scheme="wdls", w_min=0.1, feedback_gain=12.0, gain_shaping=False),
        _trajectory2("traj2-a", scheme="dls", estimator="two"),
        _trajectory2("traj2-b", scheme="dls", estimator="one"),
    )
}

_TOP_FIELDS = ("name", "q0", "dp", "duration", "blend", "ik")
_TABLES = ("robot", "servo")
_IK_FIELDS = tuple(f.name for f in dataclasses.fields(IKParameters))


def case_from_dict(data: dict, relative_to: Path | None = None) -> Case:
    """Build a case from the fields of a TOML case file (see the module docstring).

    Relative paths of a ``[robot]`` table are relative to ``relative_to`` (the case file's folder).
    """
    if not isinstance(data, dict):
        raise InputError("case", f"must be a table of fields, got {type(data).__name__}")
    extra = sorted(set(data) - set(_TOP_FIELDS) - set(_TABLES), key=str)
    if extra:
        raise InputError(field_name(extra[0]), f"unknown field; allowed: {', '.join(_TOP_FIELDS + _TABLES)}")
    for name in _TOP_FIELDS:
        if name not in data:
            raise InputError(name, "missing required field")
    ik = data["ik"]
    if not isinstance(ik, dict):
        raise InputError("ik", f"must be a table ([ik]), got {type(ik).__name__}")
    extra = sorted(set(ik) - set(_IK_FIELDS), key=str)
    if extra:
        raise InputError(f"ik.{field_name(extra[0])}", f"unknown field; allowed: {', '.join(_IK_FIELDS)}")
    if "scheme" not in ik:
        raise InputError("ik.scheme", "missing required field")
    return Case(
        name=data["name"],
        q0=data["q0"],
        dp=data["dp"],
        duration=data["duration"],
        blend=data["blend"],
        ik=IKParameters(**ik),
        robot=RobotSpec.from_table(data["robot"], relative_to or Path.cwd()) if "robot" in data else None,
        servo=ServoSpec.from_table(data["servo"]) if "servo" in data else IDEAL_SERVO,
    )


def load_case_file(path: Path) -> Case:
    """Read and validate a TOML case file (:func:`irb_drake.io.toml_file.read_toml_file`)."""
    data = read_toml_file("case", path)
    return case_from_dict(data, Path(path).resolve().parent)


def load_case(spec: str) -> Case:
    """A built-in case by name, or a TOML case file by path."""
    if spec in BUILTIN_CASES:
        return BUILTIN_CASES[spec]
    path = Path(spec)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise InputError("case", f"no such case file: {quote(spec)}")
        return load_case_file(path)
    names = ", ".join(BUILTIN_CASES)
    raise InputError("case", f"unknown case {quote(spec)}; built-in cases are {names}, or give a .toml file")


def step_count(duration_s: float, period_s: float = CONTROL_PERIOD_S) -> int:
    """Control periods needed to cover ``duration_s``: the run ends at the first sample at or after it."""
    return max(1, math.ceil(duration_s / period_s - 1e-9))
