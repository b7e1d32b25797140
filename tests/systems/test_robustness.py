"""Robustness: exact singularities, lagging estimates, bad inputs at the ports, unreachable targets."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import ConstantVectorSource

from irb_drake.control.cycle import IKCycle
from irb_drake.control.faults import FAULT_NAMES
from irb_drake.control.faults import input_fault_code as _input_fault_code
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.io.parameters import IKParameters
from irb_drake.model.joint_limits import JointLimits
from irb_drake.model.kinematics import jacobian, kinematics, shoulder_singular_q2
from irb_drake.model.robot import IRB2000
from irb_drake.sim.simulation import run_case
from irb_drake.systems import DampedLeastSquaresIK
from irb_drake.viz.teleop import build_teleop_diagram, teleop_logs
from tests.law import ClosedLoop, run_cycle
from tests.law import estimate_view as estimate_from_svd


def input_fault_code(q, p_d, R_d, v_d):
    return _input_fault_code(
        q, p_d, R_d, v_d, JointLimits(IRB2000.lower_limits, IRB2000.upper_limits, IRB2000.speed_limits)
    )


V = np.array([0.1, 0.2, -0.1, 0.0, 0.0, 0.0])
CYCLES = [run_cycle]


def shoulder_singular(q: np.ndarray) -> np.ndarray:
    """q with q2 moved so that the wrist centre is on the joint 1 axis."""
    out = q.copy()
    out[1] = shoulder_singular_q2(q[2])
    return out


WRIST = np.array([0.0, 0.3, -1.5, 0.4, 0.0, 0.2])
SHOULDER = shoulder_singular(np.array([0.2, 0.0, -1.5708, 0.5, 0.8, 0.1]))
BOTH = shoulder_singular(np.array([0.2, 0.0, -1.5708, np.pi / 2, 0.0, 0.1]))  # q4 = pi/2: rank 4 (as in Trajectory 2)


@pytest.mark.parametrize("cycle", CYCLES)
@pytest.mark.parametrize("q5", [0.0, 1e-9, 1e-7, 1e-5])
def test_lagging_estimate_at_the_wrist_singularity_stays_damped(cycle, q5):
    """The estimate says far from singular (lambda = 0) while J is (nearly) singular."""
    q = WRIST.copy()
    q[4] = q5
    k = kinematics(q)
    stale = estimate_from_svd(kinematics(q + np.array([0, 0, 0, 0, 0.3, 0])).J)
    assert stale.sigma6 > 0.04  # the damping law gives lambda = 0
    c = cycle(q, k.p_m, k.R, V, stale, IKParameters().cycle_settings())
    assert bool(c.damping_fallback)
    assert np.isfinite(c.solved_joint_velocity).all()
    # damped again: the DLS bound |qdot| <= |v| / (2 lambda) holds with the raised damping
    assert float(c.damping) > 0.03
    assert np.linalg.norm(c.solved_joint_velocity) <= np.linalg.norm(V) / (2 * float(c.damping)) * (1 + 1e-9)
    assert c.estimate.sigma6 < 0.04  # the estimate caught up


@pytest.mark.parametrize("cycle", CYCLES)
def test_plain_inverse_at_an_exact_singularity_does_not_fail(cycle):
    k = kinematics(WRIST)
    c = cycle(WRIST, k.p_m, k.R, V, estimate_from_svd(k.J), IKParameters(lambda_max=0.0).cycle_settings())
    assert np.isfinite(c.joint_increments).all()
    assert (np.abs(c.joint_velocity_command) <= IRB2000.speed_limits * (1 + 1e-12)).all()


@pytest.mark.parametrize(("name", "q0"), [("wrist", WRIST), ("shoulder", SHOULDER), ("both", BOTH)])
def test_exactly_singular_starts_and_passages(name, q0):
    sigma = np.linalg.svd(jacobian(q0), compute_uv=False)
    assert sigma[-1] < 1e-12 and (name != "both" or sigma[-2] < 1e-9)
    for scheme in ("dls", "wdls"):
        twist = np.array([0.1, -0.1, 0.05, 0.0, 0.0, 0.2])
        built = build_teleop_diagram(
            IKParameters(scheme=scheme, feedback_gain=12.0), q0, command=ConstantVectorSource(twist), log=True
        )
        simulator = Simulator(built.diagram)
        simulator.Initialize()
        simulator.AdvanceTo(1.5)
        logs = teleop_logs(built, simulator)
        for key in ("q", "qdot", "qdot_command", "sigma_estimates", "damping"):
            assert np.isfinite(logs[key]).all(), key
        assert (np.abs(logs["qdot"]) <= IRB2000.speed_limits * (1 + 1e-12)).all()
        assert (logs["q"] >= IRB2000.lower_limits).all() and (logs["q"] <= IRB2000.upper_limits).all()
        assert (logs["sigma_estimates"] >= 0).all()
        moved = kinematics(logs["q"][-1]).p_m - kinematics(logs["q"][0]).p_m
        assert np.dot(moved, twist[:3] / np.linalg.norm(twist[:3])) > 0.1  # of 0.22 m commanded: it got going


@pytest.mark.parametrize("cycle", CYCLES)
@pytest.mark.parametrize(
    ("field", "bad", "flag"),
    [
        ("q", np.array([0, 0.3, np.nan, 0, 0.1, 0]), "joint_positions_not_finite"),
        ("q", np.array([0, 0.3, -1.5, 0, 3.0, 0]), "joint_positions_out_of_range"),
        ("p_d", np.array([np.nan, 0.9, 0.8]), "desired_position_invalid"),
        ("p_d", np.array([1e9, 0.9, 0.8]), "desired_position_invalid"),
        ("R_d", np.full((3, 3), np.inf), "desired_orientation_invalid"),
        ("R_d", 2 * np.eye(3), "desired_orientation_invalid"),
        ("v_d", np.array([0, np.inf, 0, 0, 0, 0]), "desired_velocity_not_finite"),
        ("v_d", np.array([0, 1e6, 0, 0, 0, 0]), "desired_velocity_absurd"),
    ],
)
def test_bad_inputs_give_zero_increments_and_a_fault(cycle, field, bad, flag):
    q = np.array([0.0, 0.3, -1.5, 0.0, 0.1, 0.0])
    k = kinematics(q)
    inputs = {"q": q, "p_d": k.p_m, "R_d": k.R, "v_d": V}
    inputs[field] = bad
    estimate = estimate_from_svd(k.J)
    c = cycle(inputs["q"], inputs["p_d"], inputs["R_d"], inputs["v_d"], estimate, IKParameters().cycle_settings())
    assert int(c.fault) & FAULT_NAMES[flag]
    np.testing.assert_array_equal(c.joint_increments, 0.0)
    for name in IKCycle.FIELDS:
        value = getattr(c, name)
        arrays = value if isinstance(value, tuple) else (value,)
        for a in arrays:
            assert np.isfinite(np.asarray(a, dtype=float)).all(), name
    np.testing.assert_array_equal(c.estimate.sigma6, estimate.sigma6)  # the estimate is held


def test_fault_codes_are_vectorised_and_zero_for_good_input():
    q = np.array([[0.0, 0.3, -1.5, 0.0, 0.1, 0.0]] * 2)
    k = kinematics(q)
    v = np.stack([V, V])
    v[1, 0] = np.nan
    codes = input_fault_code(q, k.p_m, k.R, v)
    assert codes[0] == 0 and codes[1] == FAULT_NAMES["desired_velocity_not_finite"]


def test_controller_reports_the_fault_at_its_port():
    controller = DampedLeastSquaresIK(IKParameters())
    context = controller.CreateDefaultContext()
    q = np.array([0.0, 0.3, -1.5, 0.0, 0.1, 0.0])
    k = kinematics(q)
    context.SetDiscreteState(estimate_from_svd(k.J).as_vector())
    controller.GetInputPort("joint_positions").FixValue(context, q)
    controller.GetInputPort("desired_position").FixValue(context, [np.nan, 0.0, 0.0])
    controller.GetInputPort("desired_orientation").FixValue(context, k.R.reshape(9))
    controller.GetInputPort("desired_velocity").FixValue(context, V)
    np.testing.assert_array_equal(controller.GetOutputPort("joint_increments").Eval(context), 0.0)
    assert controller.GetOutputPort("fault").Eval(context)[0] == FAULT_NAMES["desired_position_invalid"]


def test_a_run_reports_faults_instead_of_crashing():
    """The desired velocity turns NaN, then absurd: the arm holds still, the faults are logged and summarised."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from irb_drake.analysis.summary import fault_intervals
    from irb_drake.model.robot import CONTROL_PERIOD_S as T
    from irb_drake.sim.builders import add_dls_ik_loop

    q0 = np.array(BUILTIN_CASES["traj1-dls"].q0)
    start = kinematics(q0)
    good, nan, absurd = [0.05, 0.05, 0, 0, 0, 0], [np.nan] * 6, [1e7, 0, 0, 0, 0, 0]
    times = [0.0, 0.3, 0.3 + 1e-6, 0.6, 0.6 + 1e-6, 0.9, 0.9 + 1e-6, 1.2]
    values = np.array([good, good, nan, nan, absurd, absurd, good, good]).T
    builder = DiagramBuilder()
    loop = add_dls_ik_loop(builder, IKParameters(feedback_gain=12.0), q0)
    velocity = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(times, values)))
    pose = builder.AddSystem(ConstantVectorSource(start.p_m))
    orientation = builder.AddSystem(ConstantVectorSource(start.R.reshape(9)))
    builder.Connect(velocity.get_output_port(), loop.controller.GetInputPort("desired_velocity"))
    builder.Connect(pose.get_output_port(), loop.controller.GetInputPort("desired_position"))
    builder.Connect(orientation.get_output_port(), loop.controller.GetInputPort("desired_orientation"))
    q_log = LogVectorOutput(loop.servo.GetOutputPort("joint_positions"), builder, T)
    fault_log = LogVectorOutput(loop.controller.GetOutputPort("fault"), builder, T)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(1.2)
    t = q_log.FindLog(simulator.get_context()).sample_times()
    q = q_log.FindLog(simulator.get_context()).data().T
    fault = fault_log.FindLog(simulator.get_context()).data()[0]
    assert np.isfinite(q).all()
    inside = (t > 0.31) & (t < 0.89)
    assert (q[inside] == q[inside][0]).all()  # held still while faulted
    assert (fault[inside] != 0).all() and (fault[t < 0.29] == 0).all() and (fault[t > 0.91] == 0).all()
    intervals = fault_intervals(t, fault, T)
    assert [names for _, _, names in intervals] == [["desired_velocity_absurd", "desired_velocity_not_finite"]]
    assert intervals[0][0] == pytest.approx(0.312, abs=0.013) and intervals[0][1] == pytest.approx(0.9, abs=0.013)
    assert not np.allclose(q[-1], q[inside][0])  # and it moved again afterwards


def test_targets_outside_the_workspace_stretch_the_arm_damped_and_are_reported():
    case = BUILTIN_CASES["traj1-wdls-fb"].replace(name="too-far", dp=(0.0, 1.5, 0.3), duration=2.0)
    result = run_case(case)
    logs, s = result.logs, result.summary
    for key in ("q", "qdot", "qdot_command", "sigma_estimates"):
        assert np.isfinite(logs[key]).all()
    assert (np.abs(logs["qdot"]) <= IRB2000.speed_limits * (1 + 1e-12)).all()
    assert (logs["q"] >= IRB2000.lower_limits).all() and (logs["q"] <= IRB2000.upper_limits).all()
    assert s.target_reachable is False and "out of reach" in s.target_unreachable_reason
    assert s.target_reached is False
    assert s.final_translation_error_m > 0.3
    assert s.range_limit_intervals_s  # it stopped at joint limits


def test_a_reachable_target_is_reported_reached():
    s = run_case(BUILTIN_CASES["traj1-wdls-fb"]).summary
    assert s.target_reachable is True and s.target_reached is True and s.fault_count == 0


def test_target_past_a_joint_limit_is_reported():
    # joint 1 is limited to +-0.99 rad: a target behind the robot needs q1 near pi
    case = BUILTIN_CASES["traj1-dls-fb"].replace(name="behind", dp=(0.0, -1.8, 0.0), duration=2.0)
    s = run_case(case).summary
    assert s.target_reachable is False and s.target_reached is False


def test_estimator_health_through_crossings():
    """Along Trajectory 2 (two crossings): unit, orthogonal vectors, non-negative estimates, recovery."""
    from irb_drake.control import layout
    from irb_drake.control.cycle import start_estimate
    from irb_drake.control.estimator import SingularValueEstimate
    from irb_drake.control.weighting import weighted_jacobians
    from irb_drake.model.kinematics import IRB2000_KINEMATICS as model
    from irb_drake.motion.blended_line import desired_motion

    case = BUILTIN_CASES["traj2-a"]
    settings = case.ik.cycle_settings()
    q = np.array(case.q0)
    start = kinematics(q)
    est = start_estimate(q, settings, model)
    loop = ClosedLoop(settings, model, 0.012)
    est_out, out = loop.est_out, loop.out
    at = layout.result_slices(6)
    crossings, errors = [], []
    for k in range(84):
        p_d, v_d = desired_motion(k * 0.012, start.p_m, case.dp, case.duration, case.blend)
        loop.step(q, p_d, start.R, v_d, est)
        e = SingularValueEstimate.from_vector(est_out)
        assert abs(np.linalg.norm(e.v5) - 1) < 1e-9 and abs(np.linalg.norm(e.v6) - 1) < 1e-9
        assert abs(e.v5 @ e.v6) < 1e-9
        assert e.sigma6 >= 0 and e.sigma5 >= e.sigma6 and np.isfinite([e.sigma5, e.sigma6]).all()
        if out[at["estimate_crossing"]][0]:
            crossings.append(k)
        Jt = weighted_jacobians(kinematics(q).J, out[at["wrist_weight"]][0])
        sigma = np.linalg.svd(Jt, compute_uv=False)
        errors.append(abs(e.sigma6 - sigma[5]))
        q = q + loop.applied
        est = est_out.copy()
    assert len(crossings) == 2
    errors = np.array(errors)
    for k in crossings:  # ten cycles after a crossing the estimate is back on the true sigma6
        assert errors[k + 10 : k + 13].max() < 1e-3
    assert errors.max() < 5e-3
