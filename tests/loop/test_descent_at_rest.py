"""The descent at rest (``ik.descent_at_rest``): toward a target at rest, the law's increment cut by halvings to
the largest step that lowers ``|e|^2`` as Armijo's rule asks, checked on MultibodyPlant's kinematics."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.trajectories import PiecewisePose

from irb_drake.control import layout
from irb_drake.control.cycle import start_estimate
from irb_drake.loop.closed_loop import DESCENT_FRACTION, SMALLEST_DESCENT_STEP, BoundCycle
from irb_drake.model.arm import compiled_arm
from irb_drake.model.plant_kinematics import PlantKinematics
from irb_drake.studies.side_by_side import simulate_side_by_side
from irb_drake.systems import DampedLeastSquaresIntegrator
from irb_drake.systems.damped_least_squares_parameters import DROP_IN_IK

from ..arms import UR5, UR5_OUT_OF_REACH_START, plant_of, pose
from ..systems.test_drop_in_out_of_reach import pose_error

T = 0.012


@pytest.fixture(scope="module")
def ur5():
    plant = plant_of(UR5)
    return plant, PlantKinematics.from_plant(plant, plant.world_frame(), plant.GetFrameByName("tool0"))


def increments(model, ik, q, X_d, v_d, estimate) -> np.ndarray:
    cycle = BoundCycle(ik.cycle_settings(model.wrist_joints), compiled_arm(model), T)
    n = model.num_joints
    values = np.empty(layout.result_size(n) + layout.estimate_size(n))
    cycle.step(q, X_d.translation(), X_d.rotation().matrix(), v_d, estimate, values)
    return values[layout.result_slices(n)["joint_increments"]].copy()


def chattering_states(plant, model, X_d, steps: int):
    """The joint angles and estimates of the law without the descent, held on ``X_d`` from the start of
    :data:`UR5_OUT_OF_REACH_START`, at each of its last ``steps`` samples of 3 s."""
    free = dataclasses.replace(DROP_IN_IK, descent_at_rest=False)
    ours = DampedLeastSquaresIntegrator(plant, plant.GetFrameByName("tool0"), T, free)
    states = []

    def keep(k, context):
        own = ours.GetMyContextFromRoot(context)
        q = ours.GetOutputPort("joint_positions").Eval(own)
        states.append((np.array(q), np.array(ours.last_cycle(own).estimate)))

    simulate_side_by_side(
        PiecewisePose.MakeLinear([0.0, 3.0], [X_d, X_d]), {"ours": ours}, UR5_OUT_OF_REACH_START, 3.0, on_sample=keep
    )
    return states[-steps:]


def test_out_of_reach_the_step_kept_is_the_largest_halving_that_armijos_rule_accepts(ur5):
    """At 40 states of the law chattering on a target 1 m away at rest (without the descent), the increment with
    the descent is ``a`` times the law's, ``a`` the first of 1, 1/2, ... 1/16 whose step lowers ``|e|^2`` by
    ``DESCENT_FRACTION`` of what the Jacobian predicts (MultibodyPlant's pose and Jacobian, eq. 26 written in the
    test), or 0 when none does."""
    plant, model = ur5
    free = dataclasses.replace(DROP_IN_IK, descent_at_rest=False)
    context = plant.CreateDefaultContext()
    E = plant.GetFrameByName("tool0")
    X = pose(plant, "tool0", UR5_OUT_OF_REACH_START)
    X_d = RigidTransform(X.rotation(), X.translation() + np.array([1.0, 0.0, 0.0]))
    kept = set()
    for q, estimate in chattering_states(plant, model, X_d, 40):
        dq_law = increments(model, free, q, X_d, np.zeros(6), estimate)
        dq = increments(model, DROP_IN_IK, q, X_d, np.zeros(6), estimate)
        plant.SetPositions(context, q)
        J = plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, E, np.zeros(3), plant.world_frame(), plant.world_frame()
        )
        J = np.vstack([J[3:], J[:3]])  # Drake's [w; v] as [v; w]
        e0 = pose_error(pose(plant, "tool0", q), X_d)

        def accepted(a: float, q=q, dq_law=dq_law, J=J, e0=e0) -> bool:
            predicted = e0 @ e0 - np.sum((e0 - a * J @ dq_law) ** 2)
            e = pose_error(pose(plant, "tool0", q + a * dq_law), X_d)
            return predicted > 0 and e0 @ e0 - e @ e >= DESCENT_FRACTION * predicted

        steps = [0.5**k for k in range(5)]
        assert SMALLEST_DESCENT_STEP == steps[-1]
        a = next((s for s in steps if accepted(s)), 0.0)
        np.testing.assert_allclose(dq, a * dq_law, rtol=0, atol=1e-15)
        kept.add(a)
    assert 0.0 in kept and len(kept) >= 2, kept  # the law's steps overshoot here


def test_a_moving_target_or_one_within_the_tolerances_gets_the_laws_whole_step(ur5):
    """The descent acts only toward a target at rest that is not reached: with the target moving (10 cm/s), or
    within 0.5 mm of it, the increment is the law's, bit for bit."""
    plant, model = ur5
    free = dataclasses.replace(DROP_IN_IK, descent_at_rest=False)
    q = np.array([0.0, -1.2, 1.6, -1.9, -1.2, 0.0])
    X = pose(plant, "tool0", q)
    far = RigidTransform(X.rotation(), X.translation() + np.array([1.0, 0.0, 0.0]))
    near = RigidTransform(X.rotation(), X.translation() + np.array([5e-4, 0.0, 0.0]))
    moving = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    estimate = start_estimate(q, DROP_IN_IK.cycle_settings(model.wrist_joints), model)
    for X_d, v_d in ((far, moving), (near, np.zeros(6))):
        np.testing.assert_array_equal(
            increments(model, DROP_IN_IK, q, X_d, v_d, estimate), increments(model, free, q, X_d, v_d, estimate)
        )
