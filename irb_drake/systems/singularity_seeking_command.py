"""SingularitySeekingCommand: a simulated joystick operator who keeps aiming at singular configurations.

Used by ``irb-drake soak`` (:mod:`irb_drake.studies.soak`) as the command of the teleoperation Diagram.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from irb_drake.control.feedback import orientation_errors
from irb_drake.io.cases import TRAJECTORY1_Q0_RAD
from irb_drake.model.kinematics import kinematics, shoulder_singular_q2
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000
from irb_drake.motion.twist_integration import clamp_twist

TARGET_KINDS = ("wrist", "shoulder", "both", "random")
#: Standard deviation of the command's wobble, redrawn every 25 cycles [m/s; rad/s].
_WOBBLE = np.array([0.05, 0.05, 0.05, 0.1, 0.1, 0.1])


def singular_target(rng: np.random.Generator, kind: str) -> np.ndarray:
    """A configuration of the given kind, inside the joint ranges (0.1 rad margin)."""
    margin = 0.1
    while True:
        q = rng.uniform(IRB2000.lower_limits + margin, IRB2000.upper_limits - margin)
        if kind in ("wrist", "both"):
            q[4] = 0.0
        if kind == "both":
            q[3] = rng.choice([-1.0, 1.0]) * np.pi / 2  # where both lost directions differ (rank 4)
        if kind in ("shoulder", "both"):
            q2 = shoulder_singular_q2(q[2])
            if q2 is None:
                continue
            q[1] = q2
        return q


class SingularitySeekingCommand(LeafSystem):
    """Random joystick-like twist commands aimed at singular configurations, one after another.

    .. code-block:: text

        joint_positions (6) ──> singularity_seeking_command ──> velocity_command (6) [m/s; rad/s]

    State: the target configuration and the time its segment ends.  Each
    segment (2 to 5 s) aims at a new target of a random kind; the command is
    a proportional pull towards the target pose (at most 0.3 m/s, 0.8 rad/s)
    plus a wobble.  Random draws come from ``default_rng([seed, index])``, so
    a run is reproducible.
    """

    def __init__(self, seed: int = 0, *, period_s: float = CONTROL_PERIOD_S):
        super().__init__()
        self.set_name("singularity_seeking_command")
        self._seed = int(seed)
        self._period_s = float(period_s)
        self._q = self.DeclareVectorInputPort("joint_positions", 6)
        self._target = self.DeclareDiscreteState(np.concatenate([TRAJECTORY1_Q0_RAD, [0.0, -1.0]]))  # q, t_end, index
        self.DeclareVectorOutputPort(
            "velocity_command", 6, self._calc, prerequisites_of_calc={self.all_sources_ticket()}
        )
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._period_s, offset_sec=0.0, update=self._update)

    def _update(self, context: Context, discrete_state: DiscreteValues):
        x = context.get_discrete_state(self._target).get_value()
        if context.get_time() < x[6]:
            return
        index = int(x[7]) + 1
        rng = np.random.default_rng([self._seed, index])
        kind = TARGET_KINDS[index % len(TARGET_KINDS)] if index % 7 else "random"
        target = singular_target(rng, kind)
        discrete_state.set_value(
            self._target, np.concatenate([target, [context.get_time() + rng.uniform(2, 5), index]])
        )

    def _calc(self, context: Context, output: BasicVector):
        x = context.get_discrete_state(self._target).get_value()
        here, there = kinematics(self._q.Eval(context)), kinematics(x[:6])
        step = round(context.get_time() / self._period_s)
        wobble = np.random.default_rng([self._seed, 1_000_000 + step // 25]).normal(size=6) * _WOBBLE
        twist = np.concatenate([1.5 * (there.p_m - here.p_m), 2.0 * orientation_errors(here.R, there.R)]) + wobble
        output.SetFromVector(clamp_twist(twist, 0.3, 0.8))
