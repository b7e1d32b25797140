"""The law on arms other than the IRb 2000: the task-space form of a redundant arm (n > 6) and the
singular-direction weighting, each against the paper's equations written here with a LAPACK SVD."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from irb_drake.control import layout
from irb_drake.control.cycle import start_estimate
from irb_drake.io.parameters import IKParameters
from irb_drake.model.kinematics import IRB2000_KINEMATICS
from irb_drake.model.plant_kinematics import PlantKinematics
from irb_drake.sim.builders import add_dls_ik_loop, add_singular_value_monitor, connect_desired_motion
from irb_drake.systems import CartesianTrajectorySource
from tests.arms import PACKAGES, PANDA, UR5, UR5_SHUFFLED_JOINTS
from tests.law import one_cycle

PANDA_JOINTS = [f"panda_joint{i}" for i in range(1, 8)]
#: The Panda's "ready" pose [rad], with the elbow at the same bend as franka's own examples.
PANDA_Q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785])


@pytest.fixture(scope="module")
def panda():
    return PlantKinematics(PANDA, "panda_hand", "panda_link0", joints=PANDA_JOINTS, packages=PACKAGES)


@pytest.fixture(scope="module")
def ur5():
    return PlantKinematics(UR5, "tool0", "base_link", packages=PACKAGES)


def svd_estimate(J: np.ndarray) -> np.ndarray:
    """The exact estimate vector, the oracle's way: input vectors for n = 6, output vectors for n > 6."""
    U, s, Vt = np.linalg.svd(J)
    vectors = (Vt[4], Vt[5]) if J.shape[1] == 6 else (U[:, 4], U[:, 5])
    return np.concatenate([[s[4], s[5]], *vectors])


def eq10_damping2(sigma6: float, epsilon: float, lambda_max: float) -> float:
    return 0.0 if sigma6 >= epsilon else (1.0 - (sigma6 / epsilon) ** 2) * lambda_max**2


def near_singular_panda_configurations(rng, panda, count: int) -> np.ndarray:
    """Panda configurations with joint 6 near its lower range end and random others: sigma6 spans the region."""
    q = rng.uniform(np.maximum(panda.lower_limits_rad, -2.5), np.minimum(panda.upper_limits_rad, 2.5), (count, 7))
    q[:, 5] = rng.uniform(0.0, 0.3, count)  # wrist pitch near 0: the hand's axis nears joint 5's
    q[:, 4] = 0.0
    return q


def test_the_task_space_cycle_is_the_damped_least_squares_solution(rng, panda):
    """n = 7: qdot = J^T (J J^T + lambda^2 I)^-1 v, with lambda from eq. 10 at the exact sigma6 of the six."""
    params = IKParameters(epsilon=0.2, lambda_max=0.1)
    settings = params.cycle_settings(panda.wrist_joints)
    damped = 0
    for q in near_singular_panda_configurations(rng, panda, 40):
        p, R, J = panda.pose_and_jacobian(q)
        v = rng.normal(size=6) * 0.05
        est = svd_estimate(J)
        c = one_cycle(q, p, R, v, est, settings, panda, 0.012)
        lambda2 = eq10_damping2(est[1], params.epsilon, params.lambda_max)
        assert c.damping == pytest.approx(np.sqrt(lambda2), rel=1e-12, abs=1e-15)
        expected = J.T @ np.linalg.solve(J @ J.T + lambda2 * np.eye(6), v)
        np.testing.assert_allclose(c.solved_joint_velocity, expected, rtol=1e-9, atol=1e-12)
        # the same solution as the joint-space form, which the redundant arm cannot estimate on
        joint_space = np.linalg.solve(J.T @ J + lambda2 * np.eye(7), J.T @ v) if lambda2 > 0 else expected
        np.testing.assert_allclose(expected, joint_space, rtol=1e-7, atol=1e-10)
        damped += lambda2 > 0
    assert damped >= 10  # the draw reaches into the singular region


def test_the_task_space_estimates_converge_to_the_two_smallest_of_six_singular_values(rng, panda):
    """Inverse iteration on J J^T + lambda^2 I finds sigma5 and sigma6 of J, not the null space of J^T J."""
    settings = IKParameters(epsilon=0.04, lambda_max=0.04).cycle_settings(panda.wrist_joints)
    for q in near_singular_panda_configurations(rng, panda, 5):
        p, R, J = panda.pose_and_jacobian(q)
        sigma = np.linalg.svd(J, compute_uv=False)
        est = svd_estimate(J)
        est[2:] = est[2:] + rng.normal(size=12) * 0.2  # start away from the singular vectors
        est[2:8] /= np.linalg.norm(est[2:8])
        est[8:] /= np.linalg.norm(est[8:])
        assert layout.estimate_size(7) == len(est) == 14
        for _ in range(300):
            est = one_cycle(q, p, R, np.zeros(6), est, settings, panda, 0.012).estimate
        np.testing.assert_allclose(est[:2], sigma[4:6], rtol=1e-6, atol=1e-9)
        # what the joint-space form would have estimated instead: J^T J's seventh eigenvalue, zero
        assert np.linalg.eigvalsh(J.T @ J)[0] < 1e-12 < sigma[5] ** 2


def test_the_start_estimate_of_a_redundant_arm_is_its_svd(panda):
    settings = IKParameters().cycle_settings(panda.wrist_joints)
    _, _, J = panda.pose_and_jacobian(PANDA_Q0)
    est, exact = start_estimate(PANDA_Q0, settings, panda), svd_estimate(J)
    np.testing.assert_allclose(est[:2], exact[:2], rtol=1e-12)
    for block in (slice(2, 8), slice(8, 14)):  # singular vectors up to sign
        assert abs(est[block] @ exact[block]) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("arm", ["irb2000", "ur5", "panda"])
def test_the_singular_direction_weighting_is_along_u6(rng, request, arm):
    """W = I - (1 - w) u6 u6^T with u6 the output singular direction of the estimate, and w of eq. 24."""
    model = IRB2000_KINEMATICS if arm == "irb2000" else request.getfixturevalue(arm)
    params = IKParameters(scheme="wdls", weighting="singular_direction", epsilon=0.3, lambda_max=0.1, w_min=0.1)
    settings = params.cycle_settings(model.wrist_joints)
    n = model.num_joints
    lower, upper = np.maximum(model.lower_limits_rad, -2.5), np.minimum(model.upper_limits_rad, 2.5)
    weighted = 0
    for q in rng.uniform(lower, upper, (30, n)):
        p, R, J = model.pose_and_jacobian(q)
        U, sigma, _ = np.linalg.svd(J)
        est = svd_estimate(J)
        v = rng.normal(size=6) * 0.05
        c = one_cycle(q, p, R, v, est, settings, model, 0.012)
        u6 = U[:, 5]
        assert abs(c.weighting_direction @ u6) == pytest.approx(1.0, abs=1e-9)
        w = 1.0 if sigma[5] >= params.epsilon else 0.1 + 0.9 * (sigma[5] / params.epsilon) ** 2
        assert c.wrist_weight == pytest.approx(w, rel=1e-12)
        W = np.eye(6) - (1.0 - w) * np.outer(u6, u6)
        Jt = W @ J
        lambda2 = eq10_damping2(sigma[5], params.epsilon, params.lambda_max)
        expected = Jt.T @ np.linalg.solve(Jt @ Jt.T + lambda2 * np.eye(6), W @ v)
        np.testing.assert_allclose(c.solved_joint_velocity, expected, rtol=1e-7, atol=1e-10)
        weighted += w < 1.0
    assert weighted >= 5


def test_no_weighting_has_no_direction_and_the_wrist_direction_is_the_wrist_normal(rng):
    q = rng.uniform(IRB2000_KINEMATICS.lower_limits_rad, IRB2000_KINEMATICS.upper_limits_rad)
    p, R, J = IRB2000_KINEMATICS.pose_and_jacobian(q)
    est = svd_estimate(J)
    plain = one_cycle(q, p, R, np.zeros(6), est, IKParameters().cycle_settings(), IRB2000_KINEMATICS, 0.012)
    np.testing.assert_array_equal(plain.weighting_direction, np.zeros(6))
    wrist = one_cycle(
        q, p, R, np.zeros(6), est, IKParameters(scheme="wdls").cycle_settings(), IRB2000_KINEMATICS, 0.012
    )
    np.testing.assert_allclose(wrist.weighting_direction, np.r_[np.zeros(3), np.cross(J[3:, 3], J[3:, 4])], atol=1e-15)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"weighting": "wrist"}, 'ik.weighting: scheme "dls" takes "none", got "wrist"'),
        ({"scheme": "wdls", "weighting": "none"}, 'ik.weighting: scheme "wdls" takes "wrist" or "singular_direction"'),
        ({"scheme": "wdls", "weighting": "elbow"}, "ik.weighting: must be one of"),
    ],
)
def test_a_weighting_that_does_not_fit_the_scheme_is_refused(changes, message):
    from irb_drake.errors import InputError

    with pytest.raises(InputError, match="^" + message):
        IKParameters(**changes)


@pytest.mark.parametrize("weighting", ["none", "singular_direction"])
def test_the_panda_tracks_a_line_in_a_drake_diagram_with_estimates_on_the_true_singular_values(panda, weighting):
    params = IKParameters(scheme="dls" if weighting == "none" else "wdls", weighting=weighting, feedback_gain=12.0)
    p0, R0, _ = panda.pose_and_jacobian(PANDA_Q0)
    builder = DiagramBuilder()
    source = builder.AddSystem(CartesianTrajectorySource(p0, R0, [0.1, -0.1, 0.05], 1.0, 0.2))
    loop = add_dls_ik_loop(builder, params, PANDA_Q0, model=panda)
    connect_desired_motion(builder, source, loop.controller)
    monitor = add_singular_value_monitor(builder, loop, panda)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(1.5)
    context = simulator.get_context()

    def port(system, name):
        return system.GetOutputPort(name).Eval(system.GetMyContextFromRoot(context))

    p, R, J = panda.pose_and_jacobian(port(loop.servo, "joint_positions"))
    np.testing.assert_allclose(p, p0 + np.array([0.1, -0.1, 0.05]), atol=1e-4)
    np.testing.assert_allclose(R, R0, atol=1e-4)
    assert (np.abs(port(loop.servo, "joint_velocities")) <= panda.speed_limits_rad_s * (1 + 1e-12)).all()
    sigma = np.linalg.svd(J, compute_uv=False)
    np.testing.assert_allclose(port(monitor, "jacobian_singular_values"), sigma, rtol=1e-12)
    # at rest the estimate has converged onto the two smallest of the six singular values
    np.testing.assert_allclose(port(loop.controller, "singular_value_estimates"), sigma[4:], rtol=1e-6)


def test_a_panda_case_runs_from_the_command_line_with_its_joint_names(tmp_path):
    import json

    from irb_drake.cli import main
    from tests.arms import ROBOTS

    joints = ", ".join(f'"{name}"' for name in PANDA_JOINTS)
    path = tmp_path / "panda.toml"
    path.write_text(
        'name = "panda-line"\nq0 = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785]\ndp = [0.1, -0.1, 0.05]\n'
        'duration = 1.0\nblend = 0.2\n[ik]\nscheme = "wdls"\nweighting = "singular_direction"\n'
        f'feedback_gain = 12.0\n[robot]\nmodel = "{PANDA}"\nend_effector_frame = "panda_hand"\n'
        f'base_frame = "panda_link0"\njoints = [{joints}]\n[robot.packages]\nexample-robot-data = "{ROBOTS}"\n'
    )
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["joint_names"] == PANDA_JOINTS
    assert summary["final_translation_error_m"] < 1e-3
    assert max(summary["peak_speed_fraction_of_limit"]) <= 1.0
    logs = np.load(tmp_path / "out" / "log.npz")
    assert list(logs["joint_names"]) == PANDA_JOINTS and logs["q"].shape[1] == 7
    # the log's estimates follow the two smallest of the six singular values the monitor computed
    np.testing.assert_allclose(logs["sigma_estimates"], logs["singular_values"][:, 4:], rtol=1e-3)


def _robot_case(kind: str, servo):
    from irb_drake.io.cases import case_from_dict
    from tests.arms import ROBOTS

    if kind == "ur5":
        robot = {"model": str(UR5), "end_effector_frame": "tool0", "base_frame": "base_link"}
        head = {"name": "ur5-line", "q0": [0.0, -1.2, 1.6, -1.9, -1.57, 0.0], "dp": [0.1, -0.1, 0.05]}
        ik = {"scheme": "dls", "feedback_gain": 12.0}
    else:
        robot = {
            "model": str(PANDA),
            "end_effector_frame": "panda_hand",
            "base_frame": "panda_link0",
            "joints": PANDA_JOINTS,
        }
        head = {"name": "panda-line", "q0": list(PANDA_Q0), "dp": [0.1, -0.1, 0.05]}
        ik = {"scheme": "wdls", "weighting": "singular_direction", "feedback_gain": 12.0}
    robot["packages"] = {"example-robot-data": str(ROBOTS)}
    return case_from_dict({**head, "duration": 0.36, "blend": 0.1, "ik": ik, "robot": robot, "servo": servo})


@pytest.mark.parametrize(
    ("kind", "servo"),
    [
        ("ur5", {"model": "ideal"}),
        ("ur5", {"model": "delay", "delay_periods": 2}),
        ("panda", {"model": "first_order", "time_constant_s": 0.024}),
    ],
    ids=["ur5-ideal", "ur5-delay", "panda-lag"],
)
def test_the_batch_engine_runs_any_serial_arm_and_is_its_diagram_bitwise(kind, servo):
    """A [robot] case on the batch engine (the arm's compiled serial chain) against the same case's Drake
    Diagram (the LeafSystems on the same PlantKinematics): every logged signal bit for bit, six and seven joints."""
    from irb_drake.loop.batch import simulate_batch
    from irb_drake.sim.simulation import case_model, run_case

    case = _robot_case(kind, servo)
    model = case_model(case)
    assert model.kinematics_source == "compiled serial chain"
    batch = simulate_batch([case, case.replace(name="again")], model=model)
    drake = run_case(case)
    for i in range(2):
        logs = batch.run_logs(i)
        assert set(logs) == set(drake.logs)
        for name in logs:
            np.testing.assert_array_equal(logs[name], drake.logs[name], err_msg=f"{kind} {name}")


def test_the_batch_engine_refuses_an_arm_it_cannot_compile_and_robot_cases_without_their_model():
    from irb_drake.loop.batch import simulate_batch
    from irb_drake.sim.simulation import case_model

    case = _robot_case("ur5", {"model": "ideal"})
    with pytest.raises(ValueError, match=r"\[robot\] cases need model="):
        simulate_batch([case])
    joints = list(UR5_SHUFFLED_JOINTS)
    shuffled = PlantKinematics(UR5, "tool0", "base_link", joints=joints, packages=PACKAGES)
    with pytest.raises(ValueError, match="not one serial chain"):
        simulate_batch([case], model=shuffled)
    assert case_model(case).serial_chain is not None
