"""How close the model is to the robot: the verdict bands, the servo study and the fit of the reconstruction.

Oracles: the bands written here as numbers, Drake's MultibodyPlant on a URDF
generated from a candidate table, and the report built from the Diagram's runs.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from irb_drake.model.kinematics import ClosedFormKinematics, kinematics
from irb_drake.model.robot import IRB2000
from irb_drake.model.urdf import add_irb2000, urdf_text
from irb_drake.studies.paper_report import build_report
from irb_drake.studies.reconstruction_fit import TODAY, Candidate, Evaluation, adoptable, evaluate
from irb_drake.studies.reproduce import desired_path_sigma6_of, reproduction_cases, run_all
from irb_drake.studies.servo_study import SERVO_GRID, run_with_servo
from irb_drake.studies.verdicts import Report, Row, ratio_verdict, time_verdict
from tests.conftest import random_configurations
from tests.model.test_kinematics import drake_pose_and_jacobian


@pytest.mark.parametrize(
    ("ours", "verdict"),
    [
        (1.0, "agrees"),
        (1.2, "agrees"),
        (1 / 1.2, "agrees"),
        (1.21, "same magnitude"),
        (0.51, "same magnitude"),
        (2.0, "same magnitude"),
        (2.01, "differs"),
        (0.49, "differs"),
    ],
)
def test_values_agree_within_20_percent_and_have_the_same_magnitude_within_2x(ours, verdict):
    assert ratio_verdict(ours, 1.0)[0] == verdict


@pytest.mark.parametrize(
    ("gap_s", "verdict"),
    [(0.0, "agrees"), (0.049, "agrees"), (0.051, "same magnitude"), (0.149, "same magnitude"), (0.151, "differs")],
)
def test_times_agree_within_50_ms_and_have_the_same_magnitude_within_150_ms(gap_s, verdict):
    assert time_verdict(0.6 - gap_s, 0.6) == verdict
    assert time_verdict(0.6 + gap_s, 0.6) == verdict


def test_a_candidate_table_is_the_one_multibody_plant_reads_from_its_urdf(rng):
    robot = Candidate(0.745, 0.095, 2.618, TODAY.servo).robot()
    assert robot.a2_m == 0.745 and robot.a3_m == 0.095 and tuple(robot.speed_limits[:3]) == (2.618,) * 3
    assert TODAY.robot().dh == IRB2000.dh and TODAY.robot().qdot_max_rad_s == IRB2000.qdot_max_rad_s
    plant = MultibodyPlant(0.0)
    add_irb2000(plant, robot, urdf=urdf_text(robot))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    qs = random_configurations(rng, 50)
    k = kinematics(qs, robot)
    for i, q in enumerate(qs):
        p, R, J = drake_pose_and_jacobian(plant, context, q)
        np.testing.assert_allclose(k.p_m[i], p, atol=1e-9)
        np.testing.assert_allclose(k.R[i], R, atol=1e-9)
        np.testing.assert_allclose(k.J[i], J, atol=1e-9)


def test_the_fits_evaluation_of_todays_table_is_the_reports_verdicts_from_the_diagram():
    cases = reproduction_cases()
    diagram = run_all(cases, progress=lambda line: None)
    expected = build_report(diagram, desired_path_sigma6_of(diagram))
    ours = evaluate(TODAY, cases)
    assert [r.verdict for r in ours.report.rows] == [r.verdict for r in expected.rows]
    assert [r.ours for r in ours.report.rows] == [r.ours for r in expected.rows]


def _evaluation(*verdicts: str) -> Evaluation:
    rows = [Row("c", f"q{i}", "", "", v, "") for i, v in enumerate(verdicts)]
    return Evaluation(TODAY, Report(rows=rows))


def test_a_candidate_is_adopted_only_if_it_agrees_more_and_no_row_matches_worse():
    today = _evaluation("agrees", "differs", "same magnitude")
    assert adoptable(_evaluation("agrees", "agrees", "same magnitude"), today)
    assert not adoptable(_evaluation("same magnitude", "agrees", "agrees"), today)  # row 0 agrees no more
    assert not adoptable(_evaluation("agrees", "same magnitude", "same magnitude"), today)  # no more agreements
    assert not adoptable(_evaluation("agrees", "agrees", "differs"), today)  # row 2 loses its match
    assert today.loss == 0 + 3 + 1


def test_the_servo_grid_runs_with_the_candidate_table_on_the_batch_engine():
    case = reproduction_cases()[0]
    robot = Candidate(0.64, 0.185, 2.01, SERVO_GRID[3]).robot()
    result = run_with_servo([case], SERVO_GRID[3], model=ClosedFormKinematics(robot))[case.name]
    k = kinematics(result.logs["q"], robot)
    start = kinematics(np.array(case.q0), robot)
    # The desired path starts at the candidate arm's own pose, and the monitor uses that arm's Jacobian.
    np.testing.assert_allclose(result.logs["p_desired"][0], start.p_m, atol=1e-12)
    sigma = np.linalg.svd(k.J, compute_uv=False)
    np.testing.assert_allclose(result.logs["jacobian_singular_values"], sigma, rtol=1e-12, atol=1e-14)


def test_the_trajectories_pin_the_signs_the_singularity_conditions_leave_free(rng):
    """docs/method.md, section 1: of the eight tables that the base heading, the direction of q4 and the sign of
    q5 make, only this one runs Trajectory 1 near the wrist singularity and gives Trajectory 2's two crossings.
    A variant is run in this table, its move turned and its q4 and q5 flipped; the turn is checked here on a table
    of its own, joint 1's offset turned, read by MultibodyPlant from its URDF: its poses are this table's turned
    about z (so the law, which is invariant under a rotation of the task, runs the turned move alike)."""
    from dataclasses import replace

    from irb_drake.io.cases import BUILTIN_CASES
    from irb_drake.studies.reconstruction_fit import SIGN_VARIANTS, TODAY_SIGNS, sign_variants

    t1, t2 = BUILTIN_CASES["traj1-dls"], BUILTIN_CASES["traj2-a"]
    runs = sign_variants(t1, t2)
    near = [r.variant for r in runs if r.min_sigma6_t1 < 0.1 * t1.ik.epsilon]
    two = [r.variant for r in runs if r.crossings_t2 == 2]
    assert len({r.variant for r in runs}) == len(SIGN_VARIANTS) == 8
    # as docs/method.md says: near in two (this table and its mirror in q4), two crossings in two, both in one
    assert near == [TODAY_SIGNS, replace(TODAY_SIGNS, joint4=-1)] and len(two) == 2
    assert [v for v in near if v in two] == [TODAY_SIGNS]
    heading = next(v.heading_rad for v in SIGN_VARIANTS if v.heading_rad != 0)
    dh = list(IRB2000.dh)
    dh[0] = replace(dh[0], theta_offset_rad=dh[0].theta_offset_rad + heading)
    table = replace(IRB2000, name="turned", dh=tuple(dh))
    plant = MultibodyPlant(0.0)
    add_irb2000(plant, table, urdf=urdf_text(table))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    c, s = np.cos(heading), np.sin(heading)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    qs = random_configurations(rng, 20)
    k = kinematics(qs)
    for i, q in enumerate(qs):
        p, R, _ = drake_pose_and_jacobian(plant, context, q)
        np.testing.assert_allclose(p, Rz @ k.p_m[i], atol=1e-9)
        np.testing.assert_allclose(R, Rz @ k.R[i], atol=1e-9)
