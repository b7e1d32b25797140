"""The drop-in for Drake's DifferentialInverseKinematicsIntegrator and the pose-trajectory source."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsIntegrator,
    DifferentialInverseKinematicsParameters,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource
from pydrake.trajectories import PiecewisePolynomial, PiecewisePose

from irb_drake.control.feedback import orientation_errors
from irb_drake.io.parameters import IKParameters
from irb_drake.systems import DampedLeastSquaresIntegrator, PoseTrajectorySource

from ..arms import PANDA, UR5, T, plant_of, pose


def test_the_ports_are_drakes():
    plant = plant_of(UR5)
    frame = plant.GetFrameByName("tool0")
    drake = DifferentialInverseKinematicsIntegrator(plant, frame, T, DifferentialInverseKinematicsParameters(6, 6))
    ours = DampedLeastSquaresIntegrator(plant, frame, T)

    def ports(system, count, get):
        return {get(i).get_name(): (get(i).get_data_type(), get(i).size()) for i in range(count)}

    drake_inputs = ports(drake, drake.num_input_ports(), drake.get_input_port)
    assert ports(ours, ours.num_input_ports(), ours.get_input_port) == drake_inputs
    assert ours.GetOutputPort("joint_positions").size() == drake.GetOutputPort("joint_positions").size()
    assert not ours.HasAnyDirectFeedthrough() and not drake.HasAnyDirectFeedthrough()


@pytest.mark.parametrize(
    ("urdf", "base", "frame", "joints", "q0"),
    [
        (UR5, None, "tool0", None, [0.0, -1.2, 1.6, -1.9, -1.2, 0.0]),
        (
            PANDA,
            "panda_link0",
            "panda_hand",
            [f"panda_joint{i}" for i in range(1, 8)],
            [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785],
        ),
    ],
    ids=["ur5", "panda"],
)
def test_a_piecewise_pose_is_followed_within_the_limits_by_swapping_one_line(urdf, base, frame, joints, q0):
    """The same Diagram with Drake's integrator or ours: ours ends on the target, at rest, within the limits."""
    plant = plant_of(urdf, base)
    E = plant.GetFrameByName(frame)
    ik = DampedLeastSquaresIntegrator(plant, E, T, IKParameters(feedback_gain=12.0), joints=joints)
    q0_all = ik.model.with_controlled(ik.model.default_positions, q0)
    X0 = pose(plant, frame, q0_all)
    move_m = np.array([0.05, -0.1, 0.05])
    X1 = RigidTransform(RotationMatrix.MakeZRotation(0.3) @ X0.rotation(), X0.translation() + move_m)
    zero = np.zeros((3, 1))
    trajectory = PiecewisePose.MakeCubicLinearWithEndLinearVelocity([0.0, 1.0], [X0, X1], zero, zero)
    builder = DiagramBuilder()
    source = builder.AddSystem(PoseTrajectorySource(trajectory))
    builder.AddSystem(ik)
    builder.Connect(source.GetOutputPort("X_AE_desired"), ik.GetInputPort("X_AE_desired"))
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    ik.SetPositions(ik.GetMyMutableContextFromRoot(context), q0_all)
    limits = ik.model.speed_limits_rad_s
    q_previous = q0_all
    peak = 0.0
    for k in range(1, 126):
        simulator.AdvanceTo(k * T)
        q = ik.GetOutputPort("joint_positions").Eval(ik.GetMyContextFromRoot(context))
        step = ik.model.controlled_positions(q) - ik.model.controlled_positions(q_previous)
        peak = max(peak, float(np.max(np.abs(step) / T / limits)))
        q_previous = q
    X = pose(plant, frame, q_previous)
    np.testing.assert_allclose(X.translation(), X1.translation(), atol=1e-4)
    assert np.linalg.norm(orientation_errors(X.rotation().matrix(), X1.rotation().matrix())) < 1e-4
    assert 0.0 < peak <= 1.0 + 1e-12
    held = np.setdiff1d(
        np.arange(plant.num_positions()), [plant.GetJointByName(n).position_start() for n in ik.model.joint_names]
    )
    np.testing.assert_array_equal(q_previous[held], q0_all[held])  # the Panda's fingers
    c = ik.GetMyContextFromRoot(context)
    sigma = np.linalg.svd(ik.model.pose_and_jacobian(ik.model.controlled_positions(q_previous))[2], compute_uv=False)
    np.testing.assert_allclose(ik.GetOutputPort("singular_value_estimates").Eval(c), sigma[4:], rtol=1e-3)


def test_use_robot_state_starts_each_step_from_the_measured_positions():
    plant = plant_of(UR5)
    E = plant.GetFrameByName("tool0")
    q_measured = np.array([0.1, -1.1, 1.5, -1.8, -1.2, 0.2])
    target = pose(plant, "tool0", q_measured)
    builder = DiagramBuilder()
    ik = builder.AddSystem(DampedLeastSquaresIntegrator(plant, E, T))
    desired = builder.AddSystem(ConstantValueSource(AbstractValue.Make(target)))
    builder.Connect(desired.get_output_port(), ik.GetInputPort("X_WE_desired"))
    builder.ExportInput(ik.GetInputPort("robot_state"), "robot_state")
    builder.ExportInput(ik.GetInputPort("use_robot_state"), "use_robot_state")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("robot_state").FixValue(context, np.r_[q_measured, np.zeros(6)])
    diagram.GetInputPort("use_robot_state").FixValue(context, AbstractValue.Make(True))
    ik_context = ik.GetMyMutableContextFromRoot(context)
    ik.SetPositions(ik_context, np.array([0.0, -1.2, 1.6, -1.9, -1.2, 0.0]))
    state = ik.EvalUniquePeriodicDiscreteUpdate(ik_context)
    # at the target already: the step starts from, and keeps, the measured positions
    np.testing.assert_allclose(state.get_vector(0).get_value(), q_measured, atol=1e-12)


def test_the_source_gives_a_pose_trajectorys_pose_and_velocity():
    X0 = RigidTransform([0.4, 0.0, 0.3])
    X1 = RigidTransform(RotationMatrix.MakeXRotation(0.4), [0.5, 0.2, 0.3])
    poses = PiecewisePose.MakeLinear([0.0, 2.0], [X0, X1])
    source = PoseTrajectorySource(poses)
    context = source.CreateDefaultContext()
    context.SetTime(1.0)
    X = source.GetOutputPort("X_AE_desired").Eval(context)
    np.testing.assert_allclose(X.GetAsMatrix4(), poses.GetPose(1.0).GetAsMatrix4(), atol=1e-15)
    np.testing.assert_allclose(source.GetOutputPort("desired_velocity").Eval(context), [0.05, 0.1, 0, 0.2, 0, 0])
    np.testing.assert_allclose(
        source.GetOutputPort("desired_orientation").Eval(context), X.rotation().matrix().reshape(9)
    )
    context.SetTime(3.0)  # after the end: held, at rest
    np.testing.assert_allclose(source.GetOutputPort("desired_position").Eval(context), [0.5, 0.2, 0.3])
    np.testing.assert_array_equal(source.GetOutputPort("desired_velocity").Eval(context), np.zeros(6))

    # any trajectory of 4 x 4 transforms: the velocity from dT/dt, checked by a central difference
    matrices = [
        RigidTransform(X0.rotation(), p).GetAsMatrix4() for p in ([0.4, 0, 0.3], [0.5, 0.1, 0.3], [0.5, 0.3, 0.4])
    ]
    moves = PiecewisePolynomial.CubicShapePreserving([0.0, 1.0, 2.0], matrices)
    generic = PoseTrajectorySource(moves)
    context = generic.CreateDefaultContext()
    context.SetTime(0.7)
    v = generic.GetOutputPort("desired_velocity").Eval(context)
    h = 1e-6
    np.testing.assert_allclose(v[:3], (moves.value(0.7 + h)[:3, 3] - moves.value(0.7 - h)[:3, 3]) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(v[3:], 0.0, atol=1e-15)
    with pytest.raises(ValueError, match="4 x 4"):
        PoseTrajectorySource(PiecewisePolynomial.FirstOrderHold([0.0, 1.0], np.zeros((3, 2))))
