"""The drop-in's parameters: one object a user reads and changes, with every method of Drake's
``DifferentialInverseKinematicsParameters``."""

from __future__ import annotations

import copy
import dataclasses
import logging

import numpy as np
from pydrake.solvers import SolverOptions

from irb_drake.control import layout
from irb_drake.errors import InputError
from irb_drake.io.parameters import IKParameters
from irb_drake.model.joint_limits import JointLimits, joint_limits
from irb_drake.model.robot import CONTROL_PERIOD_S

_LOG = logging.getLogger("irb_drake")

#: The law of the drop-in when none is given: the paper's DLS with the feedback gain K = 12 1/s of its Trajectory
#: 1 cases, the feedback shaped along the singular directions only, the joint limits inside the solve, and the
#: descent at rest (a target out of reach is held still where the arm settles).
DROP_IN_IK = IKParameters(
    feedback_gain=12.0, shaped_feedback="singular_directions", limit_handling="in_solve", descent_at_rest=True
)

#: Drake's settings that the law does not use, with why: stored and returned as Drake's are, and reported once, in
#: one warning, when set to anything but Drake's default.
STORED_ONLY = {
    "joint_acceleration_limits": "the law limits joint speed and range only",
    "end_effector_translational_velocity_limits": "the law does not scale its task",
    "end_effector_angular_speed_limit": "the law does not scale its task",
    "end_effector_velocity_flag": "the law tracks every component of the task",
    "maximum_scaling_to_report_stuck": "the status reports a stall by its own rule (irb_drake.loop.tracking_status)",
    "solver_options": "the law solves its system by Cholesky, with no solver to configure",
}


class DampedLeastSquaresParameters:
    """What :class:`~irb_drake.systems.DampedLeastSquaresIntegrator` runs with, read and changed through
    ``get_*`` and ``set_*`` as Drake's parameters are.  The defaults (every one of them):

    * ``ik``: :data:`DROP_IN_IK`, ``IKParameters(scheme="dls", epsilon=0.04, lambda_max=0.04,
      feedback_gain=12.0, estimator="two", shaped_feedback="singular_directions", limit_handling="in_solve",
      descent_at_rest=True)``;
    * ``time_step``: 0.012 s (the integrator's ``time_step`` replaces it, as Drake's does);
    * ``joint_position_limits``, ``joint_velocity_limits``: None, the controlled joints' limits of the plant
      (their speed limits, or the integrator's ``speed_limits_rad_s``);
    * ``nominal_joint_position``: None, the plant's default positions;
    * ``joint_centering_gain``: 0 1/s (no posture task).  Used where the arm is redundant (n > 6).

    Every other method of Drake's ``DifferentialInverseKinematicsParameters`` is here too, with Drake's default:
    those of :data:`STORED_ONLY` store their value, which the law does not use (each says so once, in one
    warning, when it is first set to anything but Drake's default); ``get_num_positions`` and
    ``get_num_velocities`` give the plant's sizes once the object is bound to one (``num_positions``, or the
    integrator's own copy).

    Vectors are over the controlled joints (n), or over all the plant's positions (Drake's convention), which
    are then cut to the controlled joints; once the sizes are known, a vector of any other size is refused.
    Velocity limits are symmetric: ``(lower, upper)`` gives ``min(-lower, upper)``.  Bad values raise
    :class:`~irb_drake.errors.InputError`.
    """

    def __init__(
        self,
        ik: IKParameters = DROP_IN_IK,
        *,
        time_step: float = CONTROL_PERIOD_S,
        joint_position_limits: tuple[np.ndarray, np.ndarray] | None = None,
        joint_velocity_limits: tuple[np.ndarray, np.ndarray] | None = None,
        nominal_joint_position: np.ndarray | None = None,
        joint_centering_gain: float | np.ndarray = 0.0,
        num_positions: int | None = None,
        num_velocities: int | None = None,
    ):
        self.revision = 0
        """Counts the changes, so that a system using the object sees them."""
        self._sizes: tuple[int, ...] = ()
        self.set_ik(ik)
        self.set_time_step(time_step)
        self.set_joint_position_limits(joint_position_limits)
        self.set_joint_velocity_limits(joint_velocity_limits)
        self.set_nominal_joint_position(nominal_joint_position)
        self.set_joint_centering_gain(joint_centering_gain)
        self._stored: dict[str, object] = {
            "joint_acceleration_limits": None,
            "end_effector_translational_velocity_limits": None,
            "end_effector_angular_speed_limit": np.inf,
            "end_effector_velocity_flag": np.ones(6, dtype=bool),
            "maximum_scaling_to_report_stuck": 0.01,
            "solver_options": SolverOptions(),
        }
        self._reported: set[str] = set()
        if num_positions is not None:  # the vectors above are checked against the sizes now
            self.bind(num_positions, num_positions if num_velocities is None else num_velocities)

    def __copy__(self) -> DampedLeastSquaresParameters:
        other = DampedLeastSquaresParameters.__new__(DampedLeastSquaresParameters)
        other.__dict__.update(self.__dict__)
        other._stored = dict(self._stored)
        other._stored["solver_options"] = copy.copy(self._stored["solver_options"])
        other._reported = set(self._reported)
        return other

    # --- the sizes ---------------------------------------------------------------------------------------------
    def bind(self, num_positions: int, num_velocities: int, num_controlled: int | None = None) -> None:
        """Know the plant's sizes (and the number of controlled joints), as Drake's object knows them from its
        constructor: vectors of other sizes are refused from now on, those set already included."""
        sizes = {int(num_positions), int(num_controlled if num_controlled is not None else num_positions)}
        if self._sizes and int(num_positions) != self.get_num_positions():
            raise InputError(
                "parameters.num_positions",
                f"the parameters are for {self.get_num_positions()} positions, the plant has {num_positions}",
            )
        self._num = (int(num_positions), int(num_velocities))
        self._sizes = tuple(sorted(sizes, reverse=True))
        vectors = [
            ("nominal_joint_position", self._nominal),
            ("joint_position_limits", None if self._position_limits is None else self._position_limits[0]),
            ("joint_velocity_limits", None if self._velocity_limits is None else self._velocity_limits[0]),
            ("joint_centering_gain", self._centering if self._centering.ndim == 1 else None),
        ]
        for field, x in vectors:
            if x is not None:
                self._check_size(field, x)

    def get_num_positions(self) -> int:
        return self._bound()[0]

    def get_num_velocities(self) -> int:
        return self._bound()[1]

    def _bound(self) -> tuple[int, int]:
        if not self._sizes:
            raise InputError(
                "parameters.num_positions",
                "not known yet: give num_positions, or read the integrator's own copy (get_parameters())",
            )
        return self._num

    def _check_size(self, field: str, x: np.ndarray) -> None:
        if self._sizes and np.asarray(x).shape[0] not in self._sizes:
            raise InputError(f"parameters.{field}", f"{_accepted(self._sizes)}, got {np.asarray(x).shape[0]}")

    # --- Drake's accessors of what the law uses ----------------------------------------------------------------
    def get_ik(self) -> IKParameters:
        return self._ik

    def set_ik(self, ik: IKParameters) -> None:
        if not isinstance(ik, IKParameters):
            raise InputError("parameters.ik", f"must be IKParameters, got {type(ik).__name__}")
        self._ik = ik
        self.revision += 1

    def get_time_step(self) -> float:
        return self._time_step

    def set_time_step(self, time_step: float) -> None:
        if isinstance(time_step, bool) or not (np.isfinite(time_step) and time_step > 0):
            raise InputError("parameters.time_step", f"must be a positive number of seconds, got {time_step!r}")
        self._time_step = float(time_step)
        self.revision += 1

    def get_joint_position_limits(self):
        return self._position_limits

    def set_joint_position_limits(self, limits) -> None:
        pair = None if limits is None else _pair("joint_position_limits", limits)
        if pair is not None:
            self._check_size("joint_position_limits", pair[0])
        self._position_limits = pair
        self.revision += 1

    def get_joint_velocity_limits(self):
        return self._velocity_limits

    def set_joint_velocity_limits(self, limits) -> None:
        pair = None if limits is None else _pair("joint_velocity_limits", limits)
        if pair is not None:
            self._check_size("joint_velocity_limits", pair[0])
            if not np.all(np.minimum(-pair[0], pair[1]) > 0):
                raise InputError("parameters.joint_velocity_limits", "each joint needs lower < 0 < upper")
        self._velocity_limits = pair
        self.revision += 1

    def get_nominal_joint_position(self):
        return self._nominal

    def set_nominal_joint_position(self, nominal) -> None:
        value = None if nominal is None else _vector("nominal_joint_position", nominal)
        if value is not None:
            self._check_size("nominal_joint_position", value)
        self._nominal = value
        self.revision += 1

    def get_joint_centering_gain(self):
        return self._centering

    def set_joint_centering_gain(self, gain) -> None:
        """A number, a vector (the diagonal) or a diagonal matrix [1/s], each >= 0."""
        g = np.asarray(gain, dtype=float)
        if g.ndim == 2:
            if g.shape[0] != g.shape[1] or np.any(g != np.diag(np.diag(g))):
                raise InputError("parameters.joint_centering_gain", "a matrix must be square and diagonal")
            g = np.diag(g).copy()
        if g.ndim > 2 or not (np.all(np.isfinite(g)) and np.all(g >= 0)):
            raise InputError("parameters.joint_centering_gain", "must be finite and >= 0")
        if g.ndim == 1:
            self._check_size("joint_centering_gain", g)
        self._centering = g
        self.revision += 1

    # --- Drake's accessors of what the law does not use (STORED_ONLY) -----------------------------------------
    def get_joint_acceleration_limits(self):
        return self._stored["joint_acceleration_limits"]

    def set_joint_acceleration_limits(self, limits) -> None:
        pair = None if limits is None else _pair("joint_acceleration_limits", limits)
        if pair is not None:
            self._check_size("joint_acceleration_limits", pair[0])
        self._store("joint_acceleration_limits", pair, pair is not None)

    def get_end_effector_translational_velocity_limits(self):
        return self._stored["end_effector_translational_velocity_limits"]

    def set_end_effector_translational_velocity_limits(self, lower, upper) -> None:
        pair = _pair("end_effector_translational_velocity_limits", (lower, upper))
        if pair[0].shape != (3,) or not np.all(pair[0] < pair[1]):
            raise InputError(
                "parameters.end_effector_translational_velocity_limits", "needs 3 values with lower < upper"
            )
        self._store("end_effector_translational_velocity_limits", pair, True)

    def get_end_effector_angular_speed_limit(self) -> float:
        return float(self._stored["end_effector_angular_speed_limit"])  # type: ignore[arg-type]

    def set_end_effector_angular_speed_limit(self, speed: float) -> None:
        if isinstance(speed, bool) or not (float(speed) > 0):
            raise InputError("parameters.end_effector_angular_speed_limit", f"must be > 0 rad/s, got {speed!r}")
        self._store("end_effector_angular_speed_limit", float(speed), np.isfinite(speed))

    def get_end_effector_velocity_flag(self) -> np.ndarray:
        return np.array(self._stored["end_effector_velocity_flag"])

    def set_end_effector_velocity_flag(self, flag_E) -> None:
        flags = np.asarray(flag_E)
        if flags.shape != (6,) or flags.dtype != bool:
            raise InputError("parameters.end_effector_velocity_flag", "needs 6 booleans")
        self._store("end_effector_velocity_flag", flags.copy(), not flags.all())

    def get_maximum_scaling_to_report_stuck(self) -> float:
        return float(self._stored["maximum_scaling_to_report_stuck"])  # type: ignore[arg-type]

    def set_maximum_scaling_to_report_stuck(self, scaling: float) -> None:
        if isinstance(scaling, bool) or not (0.0 <= float(scaling) <= 1.0):
            raise InputError("parameters.maximum_scaling_to_report_stuck", f"must be in [0, 1], got {scaling!r}")
        self._store("maximum_scaling_to_report_stuck", float(scaling), float(scaling) != 0.01)

    def get_mutable_solver_options(self) -> SolverOptions:
        self._report("solver_options")
        return self._stored["solver_options"]  # type: ignore[return-value]

    def _store(self, field: str, value, differs_from_drakes: bool) -> None:
        self._stored[field] = value
        if differs_from_drakes:
            self._report(field)

    def _report(self, field: str) -> None:
        if field not in self._reported:
            self._reported.add(field)
            _LOG.warning("DampedLeastSquaresParameters: %s is stored, not used: %s", field, STORED_ONLY[field])

    # --- what the controller reads -----------------------------------------------------------------------------
    def limits(self, model) -> JointLimits:
        """The joint limits the controller keeps, for the controlled joints of ``model``."""
        base = joint_limits(model)
        lower, upper, speed = (np.array(x) for x in (base.lower_rad, base.upper_rad, base.speed_rad_s))
        if self._position_limits is not None:
            lower, upper = (_controlled(model, x, "joint_position_limits") for x in self._position_limits)
            if not np.all(lower < upper):
                raise InputError("parameters.joint_position_limits", "each joint needs lower < upper")
        if self._velocity_limits is not None:
            low, high = (_controlled(model, x, "joint_velocity_limits") for x in self._velocity_limits)
            speed = np.minimum(-low, high)
        return JointLimits(lower, upper, speed)

    def cycle_settings(self, model) -> np.ndarray:
        """The settings vector of the law for ``model`` (:mod:`irb_drake.control.layout`), with the posture task
        where the arm is redundant and a centering gain is set."""
        vector = self._ik.cycle_settings(model.wrist_joints)
        n = model.num_joints
        if self._centering.ndim == 0:
            gains = np.full(n, float(self._centering))
        else:
            gains = _controlled(model, self._centering, "joint_centering_gain")
        nominal = None if self._nominal is None else _controlled(model, self._nominal, "nominal_joint_position")
        if n <= layout.TASK_SIZE or not np.any(gains > 0):
            return vector
        if nominal is None:
            nominal = model.controlled_positions(model.default_positions)
        return np.array(layout.settings_with_posture(vector, nominal, gains))

    # --- Drake's parameters -----------------------------------------------------------------------------------
    @classmethod
    def from_drake(cls, drake, ik: IKParameters = DROP_IN_IK) -> tuple[DampedLeastSquaresParameters, list[str]]:
        """The parameters of Drake's ``DifferentialInverseKinematicsParameters`` ``drake``, with the law ``ik``, and
        one line for each setting of Drake's that has no counterpart here (stored, and not used).

        Mapped: the time step, the joint position and velocity limits, the nominal posture and the centering gain
        (its diagonal).  Stored only (:data:`STORED_ONLY`): joint acceleration limits, end-effector velocity limits
        and flags, the stuck threshold and the solver options (this controller does not scale its task: it reports
        a stall, see ``status``)."""
        notes = []
        gain = np.asarray(drake.get_joint_centering_gain(), dtype=float)
        if np.any(gain != np.diag(np.diag(gain))):
            notes.append("joint_centering_gain: off-diagonal terms are not mapped; its diagonal is used")
        params = cls(
            ik,
            time_step=drake.get_time_step(),
            joint_position_limits=drake.get_joint_position_limits(),
            joint_velocity_limits=drake.get_joint_velocity_limits(),
            nominal_joint_position=drake.get_nominal_joint_position(),
            joint_centering_gain=np.diag(gain).copy(),
            num_positions=drake.get_num_positions(),
            num_velocities=drake.get_num_velocities(),
        )
        stored = {
            "joint_acceleration_limits": drake.get_joint_acceleration_limits(),
            "end_effector_translational_velocity_limits": drake.get_end_effector_translational_velocity_limits(),
            "end_effector_angular_speed_limit": drake.get_end_effector_angular_speed_limit(),
            "end_effector_velocity_flag": np.asarray(drake.get_end_effector_velocity_flag()).copy(),
            "maximum_scaling_to_report_stuck": drake.get_maximum_scaling_to_report_stuck(),
            "solver_options": copy.copy(drake.get_mutable_solver_options()),
        }
        differs = {
            "joint_acceleration_limits": stored["joint_acceleration_limits"] is not None,
            "end_effector_translational_velocity_limits": (
                stored["end_effector_translational_velocity_limits"] is not None
            ),
            "end_effector_angular_speed_limit": np.isfinite(stored["end_effector_angular_speed_limit"]),
            "end_effector_velocity_flag": not np.all(stored["end_effector_velocity_flag"]),
            "maximum_scaling_to_report_stuck": stored["maximum_scaling_to_report_stuck"] != 0.01,
            "solver_options": bool(stored["solver_options"].options),
        }
        params._stored.update(stored)
        for field, differ in differs.items():
            if differ:
                notes.append(f"{field}: stored, not used ({STORED_ONLY[field]})")
                params._reported.add(field)  # said in the one line of these notes
        return params, notes

    def __repr__(self) -> str:
        fields = {
            "ik": self._ik,
            "time_step": self._time_step,
            "joint_position_limits": self._position_limits,
            "joint_velocity_limits": self._velocity_limits,
            "nominal_joint_position": self._nominal,
            "joint_centering_gain": self._centering,
        }
        return f"DampedLeastSquaresParameters({', '.join(f'{k}={v!r}' for k, v in fields.items())})"

    def replace_ik(self, **changes) -> None:
        """Change fields of the law (``dataclasses.replace`` on ``ik``), validated."""
        self.set_ik(dataclasses.replace(self._ik, **changes))


def _accepted(sizes: tuple[int, ...]) -> str:
    """What a vector's size may be, in words: one per controlled joint, or one per position of the plant."""
    if len(sizes) == 1:
        return f"needs {sizes[0]} values (one per joint)"
    return f"needs {sizes[1]} values (one per controlled joint) or {sizes[0]} (one per position of the plant)"


def _vector(field: str, x) -> np.ndarray:
    v = np.array(x, dtype=float).reshape(-1)
    if not np.all(np.isfinite(v)):
        raise InputError(f"parameters.{field}", "must be finite")
    return v


def _pair(field: str, pair) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(pair, str) or len(pair) != 2:
        raise InputError(f"parameters.{field}", "must be a pair (lower, upper)")
    lower, upper = (np.array(x, dtype=float).reshape(-1) for x in pair)
    if lower.shape != upper.shape or np.any(np.isnan(lower)) or np.any(np.isnan(upper)):
        raise InputError(f"parameters.{field}", "lower and upper must be vectors of one length, without NaN")
    return lower, upper


def _controlled(model, x: np.ndarray, field: str) -> np.ndarray:
    """``x`` over the controlled joints: given for them (n,), or for all the plant's positions."""
    x = np.asarray(x, dtype=float)
    if x.shape == (model.num_joints,):
        return x
    total = model.default_positions.shape[0] if hasattr(model, "default_positions") else model.num_joints
    if x.shape == (total,):
        return model.controlled_positions(x)
    sizes = tuple(sorted({total, model.num_joints}, reverse=True))
    raise InputError(f"parameters.{field}", f"{_accepted(sizes)}, got {x.shape[0]}")
