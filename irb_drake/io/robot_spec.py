"""The ``[robot]`` table of a case file: which arm, read from which URDF or SDF (``PlantKinematics``).

Validated here as text and numbers; the model itself is parsed when the case runs
(:func:`irb_drake.sim.simulation.case_model`), which reports a missing frame or
joint, a missing speed limit, or a ``q0`` that does not fit, in the same one-line form.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from irb_drake.errors import InputError, field_name, quote
from irb_drake.io.validation import check_vector

#: The fields of the table.
ROBOT_FIELDS = (
    "model",
    "end_effector_frame",
    "base_frame",
    "joints",
    "wrist_joints",
    "speed_limits_rad_s",
    "position_limits_rad",
    "packages",
)
_REQUIRED = ("model", "end_effector_frame", "base_frame")


def _name(field: str, value) -> str:
    if not isinstance(value, str) or not value or len(value) > 200:
        raise InputError(field, f"must be a name of 1-200 characters, got {quote(value)}")
    return value


def _names(field: str, value, count: int | None = None) -> tuple[str, ...]:
    if not isinstance(value, list) or not value or len(value) > 64:
        raise InputError(field, f"must be a list of 1-64 names, got {quote(value)}")
    if count is not None and len(value) != count:
        raise InputError(field, f"must name {count} joints, got {len(value)}")
    return tuple(_name(f"{field}[{i}]", x) for i, x in enumerate(value))


@dataclass(frozen=True)
class RobotSpec:
    """An arm other than the IRb 2000 (see the README, "Case files")."""

    model: Path
    """The URDF or SDF file; relative paths are relative to the case file."""
    end_effector_frame: str
    base_frame: str
    """Welded to the world; poses and velocities are in this frame."""
    joints: tuple[str, ...] | None = None
    """The controlled joints in order (default: every actuated joint in model order)."""
    wrist_joints: tuple[str, str] | None = None
    """The two joints whose axes span the wrist normal of eq. 23 (weighted DLS)."""
    speed_limits_rad_s: tuple[float, ...] | None = None
    """Overrides the model's speed limits, one per controlled joint."""
    position_limits_rad: tuple[tuple[float, float], ...] | None = None
    """Overrides the model's joint ranges, one ``[lower, upper]`` per controlled joint."""
    packages: tuple[tuple[str, str], ...] = ()
    """``package://`` names and their folders."""

    def to_table(self) -> dict:
        """The ``[robot]`` table of this arm (what :meth:`from_table` reads)."""
        table: dict = {"model": str(self.model), "end_effector_frame": self.end_effector_frame}
        table["base_frame"] = self.base_frame
        for name in ("joints", "wrist_joints", "speed_limits_rad_s"):
            if getattr(self, name) is not None:
                table[name] = list(getattr(self, name))
        if self.position_limits_rad is not None:
            table["position_limits_rad"] = [list(pair) for pair in self.position_limits_rad]
        if self.packages:
            table["packages"] = dict(self.packages)
        return table

    @classmethod
    def from_table(cls, table, relative_to: Path) -> RobotSpec:
        """The ``[robot]`` table of a case file in folder ``relative_to``."""
        if not isinstance(table, dict):
            raise InputError("robot", f"must be a table ([robot]), got {type(table).__name__}")
        extra = sorted(set(table) - set(ROBOT_FIELDS), key=str)
        if extra:
            raise InputError(f"robot.{field_name(extra[0])}", f"unknown field; allowed: {', '.join(ROBOT_FIELDS)}")
        for name in _REQUIRED:
            if name not in table:
                raise InputError(f"robot.{name}", "missing required field")

        def path(field: str, value) -> Path:
            p = Path(_name(field, value))
            return p if p.is_absolute() else (relative_to / p)

        joints = _names("robot.joints", table["joints"]) if "joints" in table else None
        speeds = None
        if "speed_limits_rad_s" in table:
            value = table["speed_limits_rad_s"]
            count = len(joints) if joints is not None else len(value) if isinstance(value, list) else 0
            speeds = tuple(
                float(x) for x in check_vector("robot.speed_limits_rad_s", value, count, bound=1e3, unit="rad/s")
            )
        ranges = None
        if "position_limits_rad" in table:
            value = table["position_limits_rad"]
            if not isinstance(value, list) or not value or len(value) > 64:
                raise InputError(
                    "robot.position_limits_rad", f"must be a list of [lower, upper] pairs, got {quote(value)}"
                )
            ranges = tuple(
                tuple(float(x) for x in check_vector(f"robot.position_limits_rad[{i}]", pair, 2, bound=1e3, unit="rad"))
                for i, pair in enumerate(value)
            )
        packages = table.get("packages", {})
        if not isinstance(packages, dict):
            raise InputError("robot.packages", f"must be a table of names and folders, got {type(packages).__name__}")
        return cls(
            model=path("robot.model", table["model"]),
            end_effector_frame=_name("robot.end_effector_frame", table["end_effector_frame"]),
            base_frame=_name("robot.base_frame", table["base_frame"]),
            joints=joints,
            wrist_joints=_names("robot.wrist_joints", table["wrist_joints"], 2) if "wrist_joints" in table else None,  # type: ignore[arg-type]
            speed_limits_rad_s=speeds,
            position_limits_rad=ranges,  # type: ignore[arg-type]
            packages=tuple(
                (_name("robot.packages", k), str(path(f"robot.packages.{field_name(k)}", v)))
                for k, v in sorted(packages.items())
            ),
        )
