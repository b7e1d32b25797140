"""Controllers side by side in one Diagram: the same desired pose into each of them (ours and Drake's
``DifferentialInverseKinematicsIntegrator``), each started at the same joint positions, sampled at every control
period (``scripts/any_robot.py`` and the tests of the drop-in compare them this way)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.systems import PoseTrajectorySource


def simulate_side_by_side(
    trajectory,
    controllers: dict,
    q0_all: np.ndarray,
    duration_s: float,
    positions: Callable[[np.ndarray], np.ndarray] | None = None,
    on_sample: Callable | None = None,
) -> tuple[np.ndarray, dict[str, np.ndarray], object]:
    """One Diagram: a ``PoseTrajectorySource`` of ``trajectory`` into the ``X_AE_desired`` port of every controller,
    all started at ``q0_all``; the sample times ``k T`` up to ``duration_s``, each controller's ``joint_positions``
    at every sample (through ``positions``, e.g. a model's ``controlled_positions``, where given) and the root
    context at the end.  ``on_sample(k, context)``, if given, is called at each sample."""
    builder = DiagramBuilder()
    source = builder.AddSystem(PoseTrajectorySource(trajectory))
    for system in controllers.values():
        builder.AddSystem(system)
        builder.Connect(source.GetOutputPort("X_AE_desired"), system.GetInputPort("X_AE_desired"))
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    for system in controllers.values():
        system.SetPositions(system.GetMyMutableContextFromRoot(context), q0_all)
    t = np.arange(round(duration_s / CONTROL_PERIOD_S) + 1) * CONTROL_PERIOD_S
    logs: dict[str, list[np.ndarray]] = {name: [] for name in controllers}
    for k in range(len(t)):
        simulator.AdvanceTo(t[k])
        for name, system in controllers.items():
            q = system.GetOutputPort("joint_positions").Eval(system.GetMyContextFromRoot(context))
            logs[name].append(np.array(q if positions is None else positions(q), dtype=float))
        if on_sample is not None:
            on_sample(k, context)
    return t, {name: np.array(x) for name, x in logs.items()}, context
