"""The output ports that show what a control cycle computed, shared by the controller LeafSystems."""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from irb_drake.control import layout


def cycle_ports(n: int) -> dict[str, slice]:
    """The output ports that show a cycle, for an arm of ``n`` joints, and where each one's value lies in the
    controller's telemetry vector (the cycle's result, then the updated estimate): a port for each field of
    :data:`~irb_drake.control.layout.RESULT_FIELDS` but the wrist weight (:func:`declare_weight_port`), of the
    field's name, and ``singular_value_estimates`` (sigma5_hat, sigma6_hat), ``translation_error`` and
    ``orientation_error`` (the halves of ``pose_error``).  ``joint_velocity_command`` is ``joint_increments / T``."""
    ports = {name: part for name, part in layout.result_slices(n).items() if name != "wrist_weight"}
    estimate, start = layout.estimate_slices(n), layout.result_size(n)
    ports["singular_value_estimates"] = slice(start + estimate["sigma5"].start, start + estimate["sigma6"].stop)
    error = ports["pose_error"]
    ports["translation_error"] = slice(error.start, error.start + 3)
    ports["orientation_error"] = slice(error.start + 3, error.stop)
    ports["joint_velocity_command"] = ports["joint_increments"]
    return ports


def declare_cycle_ports(
    system: LeafSystem,
    names: Iterable[str],
    n: int,
    period_s: float,
    telemetry_of: Callable[[Context], np.ndarray],
    prerequisites,
) -> None:
    """Declare the output ports ``names`` of :func:`cycle_ports` on ``system``, in that order, reading the
    telemetry vector ``telemetry_of(context)``."""
    ports = cycle_ports(n)
    for name in names:
        part = ports[name]
        divisor = period_s if name == "joint_velocity_command" else 1.0

        def calc(context: Context, out: BasicVector, part=part, divisor=divisor):
            out.SetFromVector(telemetry_of(context)[part] / divisor)

        system.DeclareVectorOutputPort(name, part.stop - part.start, calc, prerequisites_of_calc=set(prerequisites))


def declare_weight_port(
    system: LeafSystem, state_of: Callable[[Context], np.ndarray], weight_of: Callable[[np.ndarray], float]
) -> None:
    """Declare ``wrist_weight``: w of eq. 24, ``weight_of`` the controller's state ``state_of(context)`` (a function
    of the discrete state alone, not of the inputs)."""

    def calc(context: Context, out: BasicVector):
        out.SetFromVector([weight_of(state_of(context))])

    system.DeclareVectorOutputPort("wrist_weight", 1, calc, prerequisites_of_calc={system.xd_ticket()})
