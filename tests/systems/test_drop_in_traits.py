"""The drop-in's system traits are those of Drake's integrator: the difference equation, the direct feedthrough,
the ports' types and sizes, in both of its logging modes."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsIntegrator,
    DifferentialInverseKinematicsParameters,
)

from irb_drake.systems import DampedLeastSquaresIntegrator

from ..arms import UR5, T, plant_of, pose


@pytest.mark.parametrize("log_only_changes", [True, False])
def test_the_traits_are_drakes(log_only_changes):
    """``IsDifferenceEquationSystem``, the discrete state groups, the direct feedthrough of every pair of Drake's
    ports and each of Drake's ports' type and size.  Fails before the fix: ours gave ``(False, 0.0)`` with
    ``log_only_when_result_state_changes=False``, where Drake's gives ``(True, 0.012)``."""
    plant = plant_of(UR5)
    E = plant.GetFrameByName("tool0")
    drake = DifferentialInverseKinematicsIntegrator(
        plant, E, T, DifferentialInverseKinematicsParameters(6, 6), log_only_when_result_state_changes=log_only_changes
    )
    ours = DampedLeastSquaresIntegrator(plant, E, T, log_only_when_result_state_changes=log_only_changes)
    assert ours.IsDifferenceEquationSystem() == drake.IsDifferenceEquationSystem()
    assert drake.IsDifferenceEquationSystem() == ((True, T) if not log_only_changes else (False, 0.0))
    groups = [system.CreateDefaultContext().num_discrete_state_groups() for system in (ours, drake)]
    assert groups[0] == groups[1]
    assert ours.HasAnyDirectFeedthrough() == drake.HasAnyDirectFeedthrough() is False
    for i in range(drake.num_input_ports()):
        port = drake.get_input_port(i)
        mine = ours.GetInputPort(port.get_name())
        assert (mine.get_data_type(), mine.size()) == (port.get_data_type(), port.size())
        for j in range(drake.num_output_ports()):
            name = drake.get_output_port(j).get_name()
            assert ours.HasDirectFeedthrough(mine.get_index(), ours.GetOutputPort(name).get_index()) is False
    for j in range(drake.num_output_ports()):
        port = drake.get_output_port(j)
        mine = ours.GetOutputPort(port.get_name())
        assert (mine.get_data_type(), mine.size()) == (port.get_data_type(), port.size())


def test_both_logging_modes_step_alike():
    """The state's layout differs between the two modes (one group, or two); ten steps toward a target give the
    same positions, estimates and diagnostics, bit for bit."""
    plant = plant_of(UR5)
    E = plant.GetFrameByName("tool0")
    q0 = np.array([0.0, -1.2, 1.6, -1.9, -1.2, 0.0])
    X = pose(plant, "tool0", q0)
    target = RigidTransform(X.rotation(), X.translation() + np.array([0.05, 0.02, 0.0]))
    runs = []
    for log_only_changes in (True, False):
        ik = DampedLeastSquaresIntegrator(plant, E, T, log_only_when_result_state_changes=log_only_changes)
        context = ik.CreateDefaultContext()
        ik.SetPositions(context, q0)
        ik.GetInputPort("X_AE_desired").FixValue(context, target)
        rows = []
        for _ in range(10):
            context.SetDiscreteState(ik.EvalUniquePeriodicDiscreteUpdate(context))
            cycle = ik.last_cycle(context)
            q = ik.GetOutputPort("joint_positions").Eval(context)
            rows.append(np.concatenate([q, cycle.result, cycle.estimate]))
        runs.append(np.array(rows))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0][0, :6], runs[0][-1, :6])
