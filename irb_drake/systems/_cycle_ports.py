"""The output ports that show what a control cycle computed, shared by the two controller LeafSystems."""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from irb_drake.control import layout
from irb_drake.control.cycle import IKCycle
from irb_drake.control.weighting import wrist_weight

#: Port name -> (size for an arm of n joints, the value from an IKCycle).
CYCLE_PORTS: dict[str, tuple[Callable[[int], int], Callable[[IKCycle], object]]] = {
    "joint_increments": (lambda n: n, lambda c: c.joint_increments_rad),
    "joint_velocity_command": (lambda n: n, lambda c: c.joint_velocity_rad_s),
    "damping": (lambda n: 1, lambda c: c.damping),
    "feedback_shaping": (lambda n: 1, lambda c: c.feedback_shaping),
    "singular_value_estimates": (lambda n: 2, lambda c: c.estimate[: layout.SIGMA6 + 1]),
    "translation_error": (lambda n: 3, lambda c: c.pose_error[:3]),
    "orientation_error": (lambda n: 3, lambda c: c.pose_error[3:]),
    "pose_error": (lambda n: 6, lambda c: c.pose_error),
    "estimate_crossing": (lambda n: 1, lambda c: c.crossed),
    "damping_fallback": (lambda n: 1, lambda c: c.damping_fallback),
    "fault": (lambda n: 1, lambda c: c.fault),
    "weighting_direction": (lambda n: 6, lambda c: c.weighting_direction),
}


def declare_cycle_ports(
    system: LeafSystem, names: Iterable[str], n: int, cycle_of: Callable[[Context], IKCycle], prerequisites
) -> None:
    """Declare the output ports ``names`` of :data:`CYCLE_PORTS` on ``system``, in that order, from ``cycle_of``."""
    for name in names:
        size, extract = CYCLE_PORTS[name]

        def calc(context: Context, out: BasicVector, extract=extract):
            value = extract(cycle_of(context))  # a float array, or a scalar (a flag, the fault mask)
            out.SetFromVector(value if isinstance(value, np.ndarray) else [float(value)])

        system.DeclareVectorOutputPort(name, size(n), calc, prerequisites_of_calc=set(prerequisites))


def declare_weight_port(system: LeafSystem, estimate_state: int, settings: np.ndarray) -> None:
    """Declare ``wrist_weight``: w of eq. 24 at the sigma6 estimate held in the discrete state group
    ``estimate_state`` (a function of the state alone, not of the inputs)."""
    record = layout.settings_record(settings)

    def calc(context: Context, out: BasicVector):
        sigma6 = context.get_discrete_state(estimate_state).get_value()[layout.SIGMA6]
        out.SetFromVector([wrist_weight(sigma6, record.epsilon, record.w_min)])

    system.DeclareVectorOutputPort("wrist_weight", 1, calc, prerequisites_of_calc={system.xd_ticket()})
