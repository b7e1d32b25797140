"""An inverse-kinematics step (:class:`IKStep`): what a controller does once per control period, whatever its law.

At sample ``t_k`` a scheme takes the measured joint angles ``q`` (n,) [rad], the desired pose ``p_d`` (3,) [m],
``R_d`` (3, 3) and velocity ``v_d`` (6,) [m/s; rad/s] of the end-effector frame in the base frame, and the state
it kept from the previous period, and writes into one vector, its telemetry,

* the cycle's result (:data:`~irb_drake.control.layout.RESULT_FIELDS`: the joint increments to command,
  within the joint limits, and what else the scheme computed; the fields it does not compute are zero),
* then its state for the next period (``state_size`` values; none for a scheme without state):

``scheme.step(q, p_d, R_d, v_d, state, telemetry)``.  :class:`~irb_drake.systems.IKController` runs any
scheme as a LeafSystem; the batch engine (:mod:`irb_drake.loop.closed_loop`) runs the compiled one, the
paper's DLS family.  The schemes:

* :class:`DampedLeastSquares`: the paper's controller and its variants (``docs/method.md``), compiled;
* :class:`VelocityLaw`: any resolved-rate law ``qdot = law(q, v)`` with ``v = v_d + K e`` (the baselines of
  :mod:`irb_drake.schemes`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from irb_drake.control import layout
from irb_drake.control.cycle import IKCycle, dls_cycle, start_estimate
from irb_drake.control.faults import kinematics_point
from irb_drake.control.feedback import pose_error
from irb_drake.control.saturation import saturate_increments
from irb_drake.control.weighting import wrist_weight
from irb_drake.loop.closed_loop import BoundCycle
from irb_drake.model.arm import compiled_arm
from irb_drake.model.joint_limits import JointLimits, joint_limits
from irb_drake.model.robot import CONTROL_PERIOD_S

#: ``step(q, p_d, R_d, v_d, state, telemetry)``: see the module's docstring.
Step = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], None]


class IKStep(Protocol):
    """What :class:`~irb_drake.systems.IKController` needs of a scheme."""

    name: str
    """The controller system's name."""
    num_joints: int
    period_s: float
    state_size: int
    """Values of state the scheme keeps from period to period (0: none)."""
    ports: tuple[str, ...]
    """The output ports that show what it computes (:func:`irb_drake.systems._cycle_ports.cycle_ports`), in order;
    ``wrist_weight`` a port of the state (:meth:`wrist_weight`)."""
    step: Step

    def start(self, q_rad: np.ndarray) -> np.ndarray:
        """The state at the start, at the measured ``q``."""
        ...

    def wrist_weight(self, state: np.ndarray) -> float:
        """w of eq. 24 at ``state`` (a scheme with the ``wrist_weight`` port)."""
        ...


def telemetry_size(scheme: IKStep) -> int:
    """Length of a scheme's telemetry vector."""
    return layout.result_size(scheme.num_joints) + scheme.state_size


def cycle_of(scheme: IKStep, telemetry: np.ndarray) -> IKCycle:
    """The named view of a scheme's telemetry vector: the cycle's result, and ``estimate`` its next state."""
    size = layout.result_size(scheme.num_joints)
    return IKCycle(telemetry[:size], telemetry[size:], scheme.num_joints, scheme.period_s)


class DampedLeastSquares:
    """The paper's scheme and its variants: one cycle of :func:`irb_drake.control.cycle.dls_cycle`, for the arm of
    ``model`` (a :class:`~irb_drake.model.kinematics.KinematicModel`), with ``settings``
    (:meth:`irb_drake.io.parameters.IKParameters.cycle_settings`).  The state is the singular-value estimate
    (:data:`~irb_drake.control.layout.ESTIMATE_FIELDS`), started from a full SVD at the measured ``q``.

    For a compiled arm (:func:`~irb_drake.model.arm.compiled_arm`: the closed-form IRb 2000, or a serial chain)
    :attr:`step` is one compiled call, kinematics and law together
    (:class:`~irb_drake.loop.closed_loop.BoundCycle`): its arrays are float64 arrays of any strides, and the
    inputs may be read-only.  Any other model's pose and Jacobian come from the model, in Python, and the law is
    the same compiled call.
    """

    ports = (
        "joint_increments",
        "joint_velocity_command",
        "damping",
        "wrist_weight",
        "feedback_shaping",
        "singular_value_estimates",
        "translation_error",
        "orientation_error",
        "estimate_crossing",
        "damping_fallback",
        "fault",
        "weighting_direction",
    )

    def __init__(
        self,
        settings: np.ndarray,
        model,
        period_s: float = CONTROL_PERIOD_S,
        *,
        name: str = "dls_ik",
        limits: JointLimits | None = None,
    ):
        self.name = name
        self.settings = np.array(settings, dtype=float)
        self.model = model
        self.num_joints = model.num_joints
        self.period_s = float(period_s)
        self.state_size = layout.estimate_size(self.num_joints)
        self._record = layout.settings_record(self.settings)
        self._sigma6_at = layout.estimate_slices(self.num_joints)["sigma6"].start
        #: The joint limits the law keeps: the model's, or ``limits``.
        self.limits = joint_limits(model) if limits is None else limits
        arm = compiled_arm(model, self.limits)
        self.step: Step = self._generic_step if arm is None else BoundCycle(self.settings, arm, self.period_s).step
        if arm is None:  # what the generic step needs, once: its work space, the result's length
            self._work = np.empty(layout.work_shape(self.num_joints))
            self._point = np.empty(self.num_joints)
            self._result_size = layout.result_size(self.num_joints)

    def start(self, q_rad: np.ndarray) -> np.ndarray:
        return start_estimate(q_rad, self.settings, self.model)

    def wrist_weight(self, state: np.ndarray) -> float:
        return wrist_weight(state[self._sigma6_at], self._record.epsilon, self._record.w_min)

    def _generic_step(self, q, p_d, R_d, v_d, state, telemetry):
        q = np.asarray(q, dtype=float)
        kinematics_point(q, self.limits, self._point)
        p, R, J = self.model.pose_and_jacobian(self._point)
        size = self._result_size
        p, R, J, p_d, R_d, v_d, state = (np.asarray(x, dtype=float) for x in (p, R, J, p_d, R_d, v_d, state))
        dls_cycle(
            q,
            p,
            R,
            J,
            p_d,
            R_d,
            v_d,
            state,
            self.settings,
            self.limits,
            self.period_s,
            telemetry[size:],
            telemetry[:size],
            self._work,
        )


#: ``qdot = law(q, v)``: a resolved-rate law, joint velocity [rad/s] for the task velocity ``v`` at ``q``.
Law = Callable[[np.ndarray, np.ndarray], np.ndarray]


class VelocityLaw:
    """Any resolved-rate law as a scheme: ``v = v_d + K e`` (``K = feedback_gain * I`` [1/s], e of eq. 26),
    ``qdot = law(q, v)``, then the increment ``T qdot`` within the joint limits (a non-finite ``qdot`` becomes
    zero).  No state.  Its result holds the pose error, ``qdot`` (``solved_joint_velocity``), the increments and
    their limit flags."""

    ports = ("joint_increments", "joint_velocity_command", "translation_error", "orientation_error")
    state_size = 0

    def __init__(self, name: str, law: Law, model, *, feedback_gain: float = 0.0, period_s: float = CONTROL_PERIOD_S):
        self.name = name
        self.law = law
        self.model = model
        self.num_joints = model.num_joints
        self.feedback_gain = float(feedback_gain)
        self.period_s = float(period_s)
        self._limits = joint_limits(model)
        self._at = layout.result_slices(self.num_joints)

    def start(self, q_rad: np.ndarray) -> np.ndarray:
        return np.zeros(0)

    def wrist_weight(self, state: np.ndarray) -> float:
        raise TypeError(f"{self.name} has no wrist weight")

    def step(self, q, p_d, R_d, v_d, state, telemetry):
        at, n = self._at, self.num_joints
        q = np.asarray(q, dtype=float)
        telemetry[:] = 0.0
        p, R, _ = self.model.pose_and_jacobian(q)
        e = telemetry[at["pose_error"]]
        p, R, p_d, R_d = (np.asarray(x, dtype=float) for x in (p, R, p_d, R_d))
        pose_error(p, R, p_d, R_d, e)
        v = np.asarray(v_d, dtype=float) + self.feedback_gain * e
        qdot = np.asarray(self.law(q, v), dtype=float).reshape(n)
        if not np.all(np.isfinite(qdot)):
            qdot = np.zeros(n)
        telemetry[at["solved_joint_velocity"]] = qdot
        flags = np.empty(n, np.uint8), np.empty(n, np.uint8)
        dq = telemetry[at["joint_increments"]]
        saturate_increments(q, qdot * self.period_s, self.period_s, self._limits, dq, *flags)
        telemetry[at["command_limited"]] = flags[0] | flags[1]
