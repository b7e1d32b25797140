"""The drop-in's parameters: one object a user reads and changes, in the shape of Drake's
``DifferentialInverseKinematicsParameters``."""

from __future__ import annotations

import dataclasses

import numpy as np

from irb_drake.control import layout
from irb_drake.errors import InputError
from irb_drake.io.parameters import IKParameters
from irb_drake.model.joint_limits import JointLimits, joint_limits
from irb_drake.model.robot import CONTROL_PERIOD_S

#: The law of the drop-in when none is given: the paper's DLS with the feedback gain K = 12 1/s of its Trajectory
#: 1 cases, the feedback shaped along the singular directions only, the joint limits inside the solve, and the
#: descent at rest (a target out of reach is held still where the arm settles).
DROP_IN_IK = IKParameters(
    feedback_gain=12.0, shaped_feedback="singular_directions", limit_handling="in_solve", descent_at_rest=True
)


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

    Vectors are over the controlled joints (n), or over all the plant's positions (Drake's convention), which
    are then cut to the controlled joints.  Velocity limits are symmetric: ``(lower, upper)`` gives
    ``min(-lower, upper)``.  Bad values raise :class:`~irb_drake.errors.InputError`.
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
    ):
        self.revision = 0
        """Counts the changes, so that a system using the object sees them."""
        self.set_ik(ik)
        self.set_time_step(time_step)
        self.set_joint_position_limits(joint_position_limits)
        self.set_joint_velocity_limits(joint_velocity_limits)
        self.set_nominal_joint_position(nominal_joint_position)
        self.set_joint_centering_gain(joint_centering_gain)

    # --- Drake's accessors -----------------------------------------------------------------------------------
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
        if not (np.isfinite(time_step) and time_step > 0):
            raise InputError("parameters.time_step", f"must be a positive number of seconds, got {time_step!r}")
        self._time_step = float(time_step)
        self.revision += 1

    def get_joint_position_limits(self):
        return self._position_limits

    def set_joint_position_limits(self, limits) -> None:
        self._position_limits = None if limits is None else _pair("joint_position_limits", limits)
        self.revision += 1

    def get_joint_velocity_limits(self):
        return self._velocity_limits

    def set_joint_velocity_limits(self, limits) -> None:
        pair = None if limits is None else _pair("joint_velocity_limits", limits)
        if pair is not None and not np.all(np.minimum(-pair[0], pair[1]) > 0):
            raise InputError("parameters.joint_velocity_limits", "each joint needs lower < 0 < upper")
        self._velocity_limits = pair
        self.revision += 1

    def get_nominal_joint_position(self):
        return self._nominal

    def set_nominal_joint_position(self, nominal) -> None:
        self._nominal = None if nominal is None else _vector("nominal_joint_position", nominal)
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
        if not (np.all(np.isfinite(g)) and np.all(g >= 0)):
            raise InputError("parameters.joint_centering_gain", "must be finite and >= 0")
        self._centering = g
        self.revision += 1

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
        if n <= layout.TASK_SIZE or not np.any(gains > 0):
            return vector
        if self._nominal is None:
            nominal = model.controlled_positions(model.default_positions)
        else:
            nominal = _controlled(model, self._nominal, "nominal_joint_position")
        return np.array(layout.settings_with_posture(vector, nominal, gains))

    # --- Drake's parameters -----------------------------------------------------------------------------------
    @classmethod
    def from_drake(cls, drake, ik: IKParameters = DROP_IN_IK) -> tuple[DampedLeastSquaresParameters, list[str]]:
        """The parameters of Drake's ``DifferentialInverseKinematicsParameters`` ``drake``, with the law ``ik``, and
        one line for each setting of Drake's that has no counterpart here (its value is then not used).

        Mapped: the time step, the joint position and velocity limits, the nominal posture and the centering gain
        (its diagonal).  Not mapped: joint acceleration limits, end-effector velocity limits and flags, the stuck
        threshold (this controller does not scale its task: it reports a stall, see ``status``)."""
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
        )
        if drake.get_joint_acceleration_limits() is not None:
            notes.append("joint_acceleration_limits: not mapped (the law limits speed and range only)")
        if drake.get_end_effector_translational_velocity_limits() is not None:
            notes.append("end_effector_translational_velocity_limits: not mapped")
        if np.isfinite(drake.get_end_effector_angular_speed_limit()):
            notes.append("end_effector_angular_speed_limit: not mapped")
        if not np.all(np.asarray(drake.get_end_effector_velocity_flag())):
            notes.append("end_effector_velocity_flag: not mapped (every task component is tracked)")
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


def _vector(field: str, x) -> np.ndarray:
    v = np.array(x, dtype=float).reshape(-1)
    if not np.all(np.isfinite(v)):
        raise InputError(f"parameters.{field}", "must be finite")
    return v


def _pair(field: str, pair) -> tuple[np.ndarray, np.ndarray]:
    if len(pair) != 2:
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
    raise InputError(f"parameters.{field}", f"needs {model.num_joints} values (or {total}), got {x.shape[0]}")
