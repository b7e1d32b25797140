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

#: Shortest and longest time spent aiming at one target [s].
SEGMENT_S = (2.0, 5.0)
TARGET_KINDS = ("wrist", "shoulder", "both", "random")
#: Standard deviation of the command's wobble, redrawn every 25 cycles [m/s; rad/s].
_WOBBLE = np.array([0.05, 0.05, 0.05, 0.1, 0.1, 0.1])


class CommandState:
    """Named parts of the command's state vector (a view: writing a part writes the vector)."""

    size = 14
    _TARGET_Q, _SEGMENT_END, _SEGMENT, _WOBBLE_PART = slice(0, 6), 6, 7, slice(8, 14)

    def __init__(self, vector: np.ndarray):
        self.vector = vector

    @property
    def target_q(self) -> np.ndarray:
        """The target joint angles [rad]."""
        return self.vector[self._TARGET_Q]

    @target_q.setter
    def target_q(self, value) -> None:
        self.vector[self._TARGET_Q] = value

    @property
    def segment_end_s(self) -> float:
        """When the segment aiming at the target ends [s]."""
        return float(self.vector[self._SEGMENT_END])

    @segment_end_s.setter
    def segment_end_s(self, value: float) -> None:
        self.vector[self._SEGMENT_END] = value

    @property
    def segment(self) -> int:
        """The index of the segment (-1 before the first)."""
        return int(self.vector[self._SEGMENT])

    @segment.setter
    def segment(self, value: int) -> None:
        self.vector[self._SEGMENT] = value

    @property
    def wobble(self) -> np.ndarray:
        """The random part of the command [m/s; rad/s]."""
        return self.vector[self._WOBBLE_PART]

    @wobble.setter
    def wobble(self, value) -> None:
        self.vector[self._WOBBLE_PART] = value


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

    State (:data:`CommandState`): the target configuration, the time its
    segment ends, the segment's index, and the wobble.  Each segment (2 to 5 s)
    aims at a new target of a random kind; the command is a proportional pull
    towards the target pose (at most 0.3 m/s, 0.8 rad/s) plus the wobble,
    redrawn every 25 periods.  Every random draw is made in the update event
    from ``default_rng([seed, index])`` with an index held in the state, so a
    run is reproducible and the output is a function of the context alone.
    """

    def __init__(self, seed: int = 0, *, period_s: float = CONTROL_PERIOD_S):
        super().__init__()
        self.set_name("singularity_seeking_command")
        self._seed = int(seed)
        self._period_s = float(period_s)
        self._q = self.DeclareVectorInputPort("joint_positions", 6)
        start = CommandState(np.zeros(CommandState.size))
        start.target_q = TRAJECTORY1_Q0_RAD
        start.segment_end_s, start.segment = 0.0, -1
        start.wobble = self._wobble(0)
        self._state = self.DeclareDiscreteState(start.vector)
        self.DeclareVectorOutputPort(
            "velocity_command", 6, self._calc, prerequisites_of_calc={self.all_sources_ticket()}
        )
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._period_s, offset_sec=0.0, update=self._update)

    def _wobble(self, step: int) -> np.ndarray:
        """The wobble of control period ``step``: redrawn every 25 periods, from the seed and its index."""
        return np.random.default_rng([self._seed, 1_000_000 + step // 25]).normal(size=6) * _WOBBLE

    def _update(self, context: Context, discrete_state: DiscreteValues):
        x = CommandState(context.get_discrete_state(self._state).get_value().copy())
        next_step = round(context.get_time() / self._period_s) + 1
        if next_step % 25 == 0:
            x.wobble = self._wobble(next_step)
        if context.get_time() >= x.segment_end_s:
            index = x.segment + 1
            rng = np.random.default_rng([self._seed, index])
            kind = TARGET_KINDS[index % len(TARGET_KINDS)] if index % 7 else "random"
            x.target_q = singular_target(rng, kind)
            x.segment_end_s = context.get_time() + rng.uniform(*SEGMENT_S)
            x.segment = index
        discrete_state.set_value(self._state, x.vector)

    def _calc(self, context: Context, output: BasicVector):
        x = CommandState(context.get_discrete_state(self._state).get_value())
        here, there = kinematics(self._q.Eval(context)), kinematics(np.asarray(x.target_q))
        pull = np.concatenate([1.5 * (there.p_m - here.p_m), 2.0 * orientation_errors(here.R, there.R)])
        output.SetFromVector(clamp_twist(pull + np.asarray(x.wobble), 0.3, 0.8))
