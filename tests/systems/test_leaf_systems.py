"""The LeafSystems and the Diagram: ports, timing, and agreement with the pure functions."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import VectorLogSink

from irb_drake.control import layout
from irb_drake.control.cycle import start_estimate
from irb_drake.control.weighting import weighted_jacobians
from irb_drake.io.cases import BUILTIN_CASES, step_count
from irb_drake.io.log_signals import LOGGED_SIGNALS
from irb_drake.io.parameters import IKParameters
from irb_drake.model.kinematics import IRB2000_KINEMATICS, kinematics
from irb_drake.model.robot import CONTROL_PERIOD_S as T
from irb_drake.model.robot import IRB2000
from irb_drake.motion.blended_line import desired_motion
from irb_drake.sim.builders import TELEMETRY_PORTS, build_case_diagram
from irb_drake.sim.simulation import run_case, simulate
from irb_drake.systems import CartesianTrajectorySource, DampedLeastSquaresIK, JointIncrementServo, SingularValueMonitor
from tests.law import ClosedLoop, saturate
from tests.law import estimate_view as estimate_from_svd
from tests.law import run_cycle as ik_cycle


def weighted_jacobian(q, w):
    return weighted_jacobians(kinematics(q).J, w)


def test_servo_applies_saturated_increments_each_period():
    q0 = np.array([0.0, 0.2, -1.5, 0.0, 0.3, 0.0])
    servo = JointIncrementServo(q0)
    context = servo.CreateDefaultContext()
    dq = np.array([0.001, 0.5, -0.002, 0.0, 0.0, -0.5])
    servo.GetInputPort("joint_increments").FixValue(context, dq)
    expected = saturate(q0, dq, T)
    np.testing.assert_allclose(servo.GetOutputPort("joint_velocities").Eval(context), expected.dq_rad / T)
    np.testing.assert_array_equal(servo.GetOutputPort("speed_saturated").Eval(context), [0, 1, 0, 0, 0, 1])
    simulator = Simulator(servo, context)
    simulator.AdvanceTo(2.5 * T)  # updates at t = 0, T, 2T
    q = servo.GetOutputPort("joint_positions").Eval(simulator.get_context())
    q_expected = q0
    for _ in range(3):
        q_expected = q_expected + saturate(q_expected, dq, T).dq_rad
    np.testing.assert_allclose(q, q_expected, atol=1e-15)


def test_trajectory_source_outputs_follow_time():
    p0, R0 = np.array([0.0, 0.9, 0.8]), np.eye(3)
    dp = np.array([0.1, 0.2, 0.3])
    source = CartesianTrajectorySource(p0, R0, dp, 1.0, 0.15)
    context = source.CreateDefaultContext()
    context.SetTime(0.4)
    p, v = desired_motion(0.4, p0, dp, 1.0, 0.15)
    np.testing.assert_allclose(source.GetOutputPort("desired_position").Eval(context), p)
    np.testing.assert_allclose(source.GetOutputPort("desired_velocity").Eval(context), v)
    np.testing.assert_allclose(source.GetOutputPort("desired_orientation").Eval(context), R0.reshape(9))


def test_controller_outputs_equal_one_ik_cycle():
    params = IKParameters(scheme="wdls", feedback_gain=12.0)
    controller = DampedLeastSquaresIK(params)
    context = controller.CreateDefaultContext()
    q = np.array([0.1, 0.3, -1.4, 0.5, 0.02, -0.3])
    k = kinematics(q)
    p_d = k.p_m + np.array([0.01, -0.02, 0.005])
    v_d = np.array([0.1, 0.2, -0.3, 0.0, 0.0, 0.0])
    est = estimate_from_svd(weighted_jacobian(q + 0.01, 1.0))
    context.SetDiscreteState(est.as_vector())
    controller.GetInputPort("joint_positions").FixValue(context, q)
    controller.GetInputPort("desired_position").FixValue(context, p_d)
    controller.GetInputPort("desired_orientation").FixValue(context, k.R.reshape(9))
    controller.GetInputPort("desired_velocity").FixValue(context, v_d)
    expected = ik_cycle(q, p_d, k.R, v_d, est, params.cycle_settings())

    def out(name):
        return controller.GetOutputPort(name).Eval(context)

    np.testing.assert_allclose(out("joint_increments"), expected.joint_increments, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(out("damping"), [expected.damping])
    np.testing.assert_allclose(out("wrist_weight"), [expected.wrist_weight])
    np.testing.assert_allclose(out("translation_error"), expected.pose_error[:3])
    np.testing.assert_allclose(
        out("singular_value_estimates"), [expected.estimate.sigma5, expected.estimate.sigma6], rtol=1e-12
    )
    assert controller.HasDirectFeedthrough(
        controller.GetInputPort("joint_positions").get_index(),
        controller.GetOutputPort("joint_increments").get_index(),
    )
    assert not controller.HasDirectFeedthrough(
        controller.GetInputPort("joint_positions").get_index(),
        controller.GetOutputPort("wrist_weight").get_index(),
    )


def reference_loop(case, steps):
    """The case simulated with the closed-loop step alone, independently of Drake's scheduling."""
    m = IRB2000_KINEMATICS
    settings = case.ik.cycle_settings()
    q = np.array(case.q0)
    start = kinematics(q)
    est = start_estimate(q, settings, m)
    loop = ClosedLoop(settings, m, T)
    qs, dqs = [], []
    for k in range(steps + 1):
        p_d, v_d = desired_motion(k * T, start.p_m, case.dp, case.duration, case.blend)
        loop.step(q, p_d, start.R, v_d, est)
        qs.append(q)
        dqs.append(loop.out[layout.result_slices(6)["joint_increments"]].copy())
        q = q + loop.applied
        est = loop.est_out.copy()
    return np.array(qs), np.array(dqs)


@pytest.mark.parametrize("name", ["traj1-wdls-fb", "traj2-a"])
def test_diagram_timing_servo_at_step_k_applies_command_from_q_k(name):
    case = BUILTIN_CASES[name]
    steps = 40
    logs = simulate(build_case_diagram(case), steps)
    assert len(logs["t"]) == steps + 1
    np.testing.assert_allclose(logs["t"], np.arange(steps + 1) * T, atol=1e-12)
    q_ref, dq_ref = reference_loop(case, steps)
    np.testing.assert_array_equal(logs["q"], q_ref)  # the same compiled functions: bitwise
    np.testing.assert_array_equal(logs["qdot_command"], dq_ref / T)
    # sample k+1 of the servo is sample k plus the command logged at sample k
    np.testing.assert_allclose(logs["q"][1:], logs["q"][:-1] + logs["qdot"][:-1] * T, atol=1e-14)


def test_initial_estimate_comes_from_a_full_svd_at_q0():
    case = BUILTIN_CASES["traj2-a"]
    built = build_case_diagram(case)
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    context = built.controller.GetMyContextFromRoot(simulator.get_context())
    est = built.controller.estimate(context)
    sigma = np.linalg.svd(weighted_jacobian(np.array(case.q0), 1.0), compute_uv=False)
    np.testing.assert_allclose([est.sigma5, est.sigma6], sigma[4:], rtol=1e-12)


def test_every_logged_signal_comes_from_the_one_telemetry_logger():
    built = build_case_diagram(BUILTIN_CASES["traj1-wdls"])
    assert set(built.loggers) == {"telemetry"}
    systems = {s.get_name(): s for s in built.diagram.GetSystems()}
    assert {"cartesian_trajectory", "dls_ik", "joint_servo", "log_telemetry"} <= set(systems)
    assert "singular_value_monitor" not in systems  # its signals come from the logs, after the run
    assert sum(isinstance(s, VectorLogSink) for s in systems.values()) == 1
    stack = systems["telemetry"]  # the systems' telemetry ports, stacked in TELEMETRY_PORTS order
    assert stack.num_input_ports() == len(TELEMETRY_PORTS)
    logs = simulate(built, 40)
    assert set(logs) == {"t", *LOGGED_SIGNALS}
    # the monitor's signals, computed after the run, against LAPACK's SVD of J and W J at the logged q and w
    # (the wrist normal of eq. 23 from each J); the run enters the singular region, where W differs from I
    J = kinematics(logs["q"]).J
    assert (logs["wrist_weight"] < 1).any()
    WJ = weighted_jacobians(J, logs["wrist_weight"])
    np.testing.assert_allclose(logs["jacobian_singular_values"], np.linalg.svd(J, compute_uv=False), rtol=1e-9)
    np.testing.assert_allclose(logs["singular_values"], np.linalg.svd(WJ, compute_uv=False), rtol=1e-9)


@pytest.mark.parametrize("case_name", ["traj1-wdls", "traj2-b"])
def test_each_logged_signal_is_the_port_of_its_name(case_name):
    """The telemetry layout against the systems' own ports: sample k of each log is what the port
    of ``LOGGED_SIGNALS`` gives at t_k, evaluated on its own."""
    case = BUILTIN_CASES[case_name]
    built = build_case_diagram(case)
    systems = built.systems()
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    k = 40
    simulator.AdvanceTo(k * T)  # the sample at t_k is published, the update at t_k is not yet done
    root = simulator.get_context()
    logs = built.collect_logs(root)
    assert logs["t"][-1] == pytest.approx(k * T)

    def port(system, name):
        return system.GetOutputPort(name).Eval(system.GetMyContextFromRoot(root))

    # the monitor's signals, computed after the run: what a SingularValueMonitor fed the same q, w, d gives
    monitor = SingularValueMonitor()
    monitor_context = monitor.CreateDefaultContext()
    for name, value in (
        ("joint_positions", port(built.servo, "joint_positions")),
        ("wrist_weight", port(built.controller, "wrist_weight")),
        ("weighting_direction", port(built.controller, "weighting_direction")),
    ):
        monitor.GetInputPort(name).FixValue(monitor_context, value)
    systems = {**systems, "monitor": monitor}
    for name, (key, port_name) in LOGGED_SIGNALS.items():
        system = systems[key]
        context = monitor_context if key == "monitor" else system.GetMyContextFromRoot(root)
        value = system.GetOutputPort(port_name).Eval(context)
        np.testing.assert_array_equal(np.atleast_1d(logs[name][-1]).astype(float), value, err_msg=name)
    # the servo reads the controller's increments through a Demultiplexer of its telemetry: the values of
    # the controller's own port of that name
    servo = built.servo
    delivered = servo.GetInputPort("joint_increments").Eval(servo.GetMyContextFromRoot(root))
    np.testing.assert_array_equal(delivered, port(built.controller, "joint_increments"))
    # ... and the controller the source's desired motion through a Demultiplexer of the source's telemetry
    controller_context = built.controller.GetMyContextFromRoot(root)
    for name in ("desired_position", "desired_velocity", "desired_orientation"):
        delivered = built.controller.GetInputPort(name).Eval(controller_context)
        np.testing.assert_array_equal(delivered, port(built.source, name), err_msg=name)


def test_step_count_covers_the_duration():
    assert step_count(1.5) == 125
    assert step_count(1.0) == 84  # 84 * 12 ms = 1.008 s, the first sample at or after 1 s
    assert step_count(0.012) == 1


def test_run_never_commands_non_finite_or_over_limit_increments():
    for case in BUILTIN_CASES.values():
        logs = run_case(case).logs
        assert np.isfinite(logs["qdot_command"]).all()
        assert (np.abs(logs["qdot_command"]) <= IRB2000.speed_limits * (1 + 1e-12)).all()
        assert (logs["q"] >= IRB2000.lower_limits).all() and (logs["q"] <= IRB2000.upper_limits).all()
