"""The baseline schemes: their laws, their adapters, and the comparison run."""

from __future__ import annotations

import numpy as np
import pytest

from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.model.kinematics import jacobian, kinematics
from irb_drake.schemes import moveit_servo, sdls
from irb_drake.schemes.catalog import SCHEMES
from irb_drake.schemes.drake_diffik import DrakeDifferentialIK
from irb_drake.studies.compare import comparison_markdown, plot_comparison, run_comparison

WELL_CONDITIONED = np.array([0.2, 0.1, -1.3, 0.6, 1.0, -0.3])


def test_well_conditioned_pose_is_below_moveit_thresholds():
    s = np.linalg.svd(jacobian(WELL_CONDITIONED), compute_uv=False)
    assert s[0] / s[-1] < moveit_servo.LOWER_THRESHOLD


def test_moveit_scaling_is_the_pseudo_inverse_far_from_singularities():
    v = np.array([0.05, -0.02, 0.03, 0.1, 0.0, -0.1])
    scale, kappa = moveit_servo.singularity_scale(WELL_CONDITIONED, v)
    assert scale == 1.0 and kappa < 17
    np.testing.assert_allclose(
        moveit_servo.moveit_servo_velocity(WELL_CONDITIONED, v), np.linalg.solve(jacobian(WELL_CONDITIONED), v)
    )


def test_moveit_scaling_ramps_between_thresholds_and_halts_beyond():
    q = WELL_CONDITIONED.copy()
    kappa = moveit_servo.singularity_scale(q, np.ones(6))[1]
    for v in (np.ones(6), -np.ones(6)):
        # thresholds placed around this kappa: halfway -> scale 1/2 whichever the direction, multiplier 1
        scale, _ = moveit_servo.singularity_scale(q, v, lower=kappa - 1, hard_stop=kappa + 1, leaving_multiplier=1.0)
        assert scale == pytest.approx(0.5)
        assert (
            moveit_servo.singularity_scale(q, v, lower=kappa / 3, hard_stop=kappa / 2, leaving_multiplier=1.0)[0] == 0
        )
    # at the wrist singularity the command is halted
    q[4] = 1e-4
    assert moveit_servo.moveit_servo_velocity(q, np.ones(6) * 0.1).tolist() == [0.0] * 6


def test_moveit_leaving_a_singularity_uses_the_relaxed_thresholds():
    q = WELL_CONDITIONED.copy()
    U = np.linalg.svd(jacobian(q))[0]
    kappa = moveit_servo.singularity_scale(q, np.zeros(6))[1]
    scales = [
        moveit_servo.singularity_scale(q, sign * U[:, -1], lower=kappa / 1.5, hard_stop=kappa * 1.2)[0]
        for sign in (1, -1)
    ]
    assert sorted(scales)[0] < 1.0 and sorted(scales)[1] == 1.0  # one direction scaled, the other not


def test_sdls_equals_the_inverse_for_small_steps_and_clamps_large_ones():
    v = np.array([0.01, 0.0, -0.01, 0.0, 0.02, 0.0])
    np.testing.assert_allclose(
        sdls.sdls_velocity(WELL_CONDITIONED, v), np.linalg.solve(jacobian(WELL_CONDITIONED), v), rtol=1e-9
    )
    fast = sdls.sdls_velocity(WELL_CONDITIONED, v * 1e4)
    assert np.abs(fast).max() * 0.012 == pytest.approx(sdls.GAMMA_MAX_RAD)
    np.testing.assert_array_equal(sdls.clamp_max_abs(np.array([1.0, -2.0]), 1.0), [0.5, -1.0])


def test_drake_differential_ik_tracks_a_feasible_command():
    law = DrakeDifferentialIK()
    v = np.array([0.02, 0.01, -0.01, 0.0, 0.05, 0.0])
    qdot = law(WELL_CONDITIONED, v)
    np.testing.assert_allclose(jacobian(WELL_CONDITIONED) @ qdot, v, atol=1e-6)
    assert law.statuses == {"kSolutionFound": 1}


def test_kdl_chain_and_solver_match_the_package():
    kdl_wdls = pytest.importorskip("irb_drake.schemes.kdl_wdls")
    try:
        law = kdl_wdls.KDLWeightedDLS(epsilon=0.04, lambda_max=0.04)
    except ImportError as err:
        pytest.skip(str(err))
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = WELL_CONDITIONED + rng.normal(scale=0.3, size=6)
        p, R = law.forward_kinematics(q)
        k = kinematics(q)
        np.testing.assert_allclose(p, k.p_m, atol=1e-12)
        np.testing.assert_allclose(R, k.R, atol=1e-12)
    v = np.array([0.05, -0.02, 0.03, 0.1, 0.0, -0.1])
    np.testing.assert_allclose(law(WELL_CONDITIONED, v), np.linalg.solve(jacobian(WELL_CONDITIONED), v), rtol=1e-7)


def test_comparison_runs_every_scheme_and_writes_its_report(tmp_path):
    short = {"Trajectory 1": BUILTIN_CASES["traj1-dls"].replace(duration=0.3, blend=0.1)}
    lines = []
    results = run_comparison(short, SCHEMES.values(), progress=lines.append)
    assert len(lines) == len(SCHEMES)
    runs = results["Trajectory 1"]
    ran = [r for r in runs if r.metrics]
    assert {r.scheme.name for r in ran} >= set(SCHEMES) - {"kdl-wdls"}
    for r in ran:
        assert np.isfinite(r.logs["qdot"]).all()
        assert r.metrics["compute_time_median_us"] > 0
    markdown = comparison_markdown(results, "test machine")
    assert markdown.count("\n| ") >= len(SCHEMES) * 2
    assert plot_comparison("Trajectory 1", runs, tmp_path / "c.png").stat().st_size > 10_000


def test_velocity_law_controller_calls_its_law_once_per_cycle():
    from irb_drake.loop.ik_step import VelocityLaw
    from irb_drake.model.kinematics import IRB2000_KINEMATICS
    from irb_drake.systems import IKController

    calls = []

    def law(q, v):
        calls.append(q.copy())
        return np.linalg.solve(jacobian(q), v)

    controller = IKController(VelocityLaw("test_law", law, IRB2000_KINEMATICS))
    context = controller.CreateDefaultContext()
    k = kinematics(WELL_CONDITIONED)
    for name, value in (
        ("joint_positions", WELL_CONDITIONED),
        ("desired_position", k.p_m),
        ("desired_orientation", k.R.reshape(9)),
        ("desired_velocity", [0.01, 0, 0, 0, 0, 0]),
    ):
        controller.GetInputPort(name).FixValue(context, value)
    dq = controller.GetOutputPort("joint_increments").Eval(context)
    qdot = controller.GetOutputPort("joint_velocity_command").Eval(context)
    assert len(calls) == 1
    np.testing.assert_allclose(qdot * 0.012, dq)
