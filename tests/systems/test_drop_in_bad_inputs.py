"""Bad inputs never reach the drop-in's state: refused at construction in one line, or answered with a FAULT
status and a held state."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix

from irb_drake.loop.tracking_status import IKStatus
from irb_drake.systems import DampedLeastSquaresIntegrator

from ..arms import PANDA, UR5, T, plant_of, pose

Q0 = np.array([0.0, -1.2, 1.6, -1.9, -1.2, 0.0])


def stepped(ik, context, steps: int = 1):
    for _ in range(steps):
        context.SetDiscreteState(ik.EvalUniquePeriodicDiscreteUpdate(context))
    return np.array(ik.GetOutputPort("joint_positions").Eval(context))


@pytest.fixture
def ur5():
    plant = plant_of(UR5)
    ik = DampedLeastSquaresIntegrator(plant, plant.GetFrameByName("tool0"), T)
    context = ik.CreateDefaultContext()
    ik.SetPositions(context, Q0)
    X = pose(plant, "tool0", Q0)
    target = RigidTransform(X.rotation(), X.translation() + np.array([0.05, 0.0, 0.0]))
    ik.GetInputPort("X_AE_desired").FixValue(context, target)
    return plant, ik, context


def test_a_nan_measurement_holds_the_state_with_a_fault_status_and_the_arm_goes_on_after(ur5):
    """A NaN ``robot_state`` with ``use_robot_state``: the positions stay, finite, the status says FAULT, and
    ForwardKinematics still answers (MultibodyPlant's pose there).  Back on the integrated state the arm moves on.
    Fails before the fix: the positions became NaN, the status said SINGULAR_REGION, and ForwardKinematics raised
    SystemExit from Drake's AllFinite."""
    plant, ik, context = ur5
    before = stepped(ik, context, 3)
    ik.GetInputPort("robot_state").FixValue(context, np.full(12, np.nan))
    use = ik.GetInputPort("use_robot_state").FixValue(context, AbstractValue.Make(True))
    held = stepped(ik, context, 2)
    np.testing.assert_array_equal(held, before)
    assert ik.status(context) == IKStatus.FAULT and ik.last_cycle(context).fault != 0
    X = ik.ForwardKinematics(context)
    np.testing.assert_allclose(X.GetAsMatrix4(), pose(plant, "tool0", before).GetAsMatrix4(), atol=1e-12)
    use.GetMutableData().set_value(False)
    moved = stepped(ik, context, 2)
    assert np.all(np.isfinite(moved)) and not np.array_equal(moved, before)
    assert ik.status(context) != IKStatus.FAULT


def test_a_nan_target_holds_the_state_with_a_fault_status(ur5):
    """A NaN ``X_AE_desired``: fault bits, and the status says FAULT (before the fix: TRACKING), the positions
    held; a finite target again moves the arm at once (the NaN target is not kept as the previous pose)."""
    plant, ik, context = ur5
    before = stepped(ik, context, 2)
    bad = RigidTransform(RotationMatrix(), np.array([np.nan, 0.0, 0.0]))
    port = ik.GetInputPort("X_AE_desired")
    port.FixValue(context, bad)
    np.testing.assert_array_equal(stepped(ik, context, 2), before)
    assert ik.status(context) == IKStatus.FAULT
    X = pose(plant, "tool0", Q0)
    port.FixValue(context, RigidTransform(X.rotation(), X.translation() + np.array([0.05, 0.0, 0.0])))
    assert not np.array_equal(stepped(ik, context), before)
    assert ik.last_cycle(context).fault == 0


def test_construction_refuses_a_frame_of_another_plant_a_boolean_time_step_and_bad_positions():
    """One-line ValueErrors.  Fails before the fix: a frame of another plant and ``time_step=True`` (taken as 1 s)
    were accepted silently."""
    ur5, panda = plant_of(UR5), plant_of(PANDA, "panda_link0")
    with pytest.raises(ValueError, match=r"^frame_E must be a frame of robot, got 'panda_hand' of another plant$"):
        DampedLeastSquaresIntegrator(ur5, panda.GetFrameByName("panda_hand"), T)
    with pytest.raises(ValueError, match=r"^frame_A must be a frame of robot"):
        DampedLeastSquaresIntegrator(ur5, panda.world_frame(), ur5.GetFrameByName("tool0"), T)
    with pytest.raises(ValueError, match=r"^time_step must be a positive number of seconds, got True$"):
        DampedLeastSquaresIntegrator(ur5, ur5.GetFrameByName("tool0"), True)
    ik = DampedLeastSquaresIntegrator(ur5, ur5.GetFrameByName("tool0"), T)
    context = ik.CreateDefaultContext()
    for bad in (np.full(6, np.nan), np.zeros(5)):
        with pytest.raises(ValueError, match=r"^positions must be 6 finite values"):
            ik.SetPositions(context, bad)
    assert np.all(np.isfinite(ik.GetOutputPort("joint_positions").Eval(context)))
