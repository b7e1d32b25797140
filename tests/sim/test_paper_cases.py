"""The paper's Section V claims, checked on the simulated case studies.

The paper reports a real robot; these tests check the comparisons it draws
(which scheme wins and by about how much, when singularities and crossings
happen), with margins, not its exact numbers (see docs/results.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.sim.simulation import run_case


@pytest.fixture(scope="module")
def results():
    return {name: run_case(case) for name, case in BUILTIN_CASES.items()}


def test_trajectory1_weighting_trades_orientation_for_translation(results):
    dls = results["traj1-dls"].summary
    wdls = results["traj1-wdls"].summary
    # paper: 0.055 m vs 0.0025 m (about 20x), 0.06 rad vs 0.12 rad (about 2x)
    assert 0.03 < dls.final_translation_error_m < 0.1
    assert dls.final_translation_error_m / wdls.final_translation_error_m > 10
    ratio_o = wdls.final_orientation_error_rad / dls.final_orientation_error_rad
    assert 1.5 < ratio_o < 3
    # weighting lowers the smallest singular value of the matrix being inverted
    assert wdls.min_sigma6 < dls.min_sigma6


def test_trajectory1_passes_close_to_the_wrist_singularity(results):
    s = results["traj1-dls"]
    assert s.summary.min_sigma6 < 0.005
    q5 = s.logs["q"][:, 4]
    assert q5.max() > 0 > q5.min()  # q5 passes through zero
    # the estimate updated at sample k sets the damping of sample k + 1 (eq. 10)
    inside = s.logs["sigma_estimates"][:-1, 1] < 0.04
    assert inside.any() and (s.logs["damping"][1:][inside] > 0).all()
    assert (s.logs["damping"][1:][~inside] == 0).all()


def test_trajectory1_joint_speeds_stay_feasible_without_feedback(results):
    for name in ("traj1-dls", "traj1-wdls"):
        s = results[name].summary
        assert s.saturation_intervals_s == []
        assert max(s.peak_joint_speed_rad_s) < 3.5  # paper: peaks about 2 rad/s


def test_trajectory1_feedback_drives_the_error_to_zero_after_the_singular_region(results):
    for name in ("traj1-dls-fb", "traj1-wdls-fb"):
        r = results[name]
        assert r.summary.final_translation_error_m < 0.005
        assert r.summary.final_orientation_error_rad < 0.005
        assert r.summary.final_translation_error_m < 0.1 * results["traj1-dls"].summary.final_translation_error_m
        # outside the singular region the estimate tracks the true sigma6
        logs = r.logs
        outside = logs["singular_values"][:, 5] > 0.06
        err = np.abs(logs["sigma_estimates"][outside, 1] - logs["singular_values"][outside, 5])
        assert err.max() < 1e-3


def test_trajectory2_crossings_are_detected_with_two_estimates(results):
    a = results["traj2-a"].summary
    b = results["traj2-b"].summary
    crossings = a.sigma_crossings_s
    assert len(crossings) == 2  # paper: at about 0.15 s and 0.37 s
    assert crossings[0] == pytest.approx(0.15, abs=0.05)
    assert crossings[1] == pytest.approx(0.37, abs=0.05)
    assert a.time_of_min_sigma6_s == pytest.approx(0.22, abs=0.05)  # wrist singularity
    assert b.sigma_crossings_s == []
    assert a.max_sigma6_estimate_error < 0.5 * b.max_sigma6_estimate_error


def test_trajectory2_sigma6_only_underdamps_the_wrist_singularity(results):
    a = results["traj2-a"]
    b = results["traj2-b"]
    # case b's estimate follows sigma5 and misses the wrist singularity: less damping there ...
    near = np.abs(a.logs["t"] - a.summary.time_of_min_sigma6_s) < 0.03
    assert b.logs["damping"][near].mean() < a.logs["damping"][near].mean()
    # ... so joint 1 runs faster (paper: saturates at -2 rad/s) and the final errors are slightly smaller
    assert b.summary.peak_joint_speed_rad_s[0] > 1.2 * a.summary.peak_joint_speed_rad_s[0]
    assert b.logs["qdot"][:, 0].min() < 0
    assert max(a.summary.peak_joint_speed_rad_s) < 1.5  # paper: below 1.2 rad/s
    assert b.summary.final_translation_error_m < a.summary.final_translation_error_m
    assert 0.015 < a.summary.final_translation_error_m < 0.06  # paper: 0.03 m


def test_the_readmes_short_account_of_the_results_is_what_the_simulation_gives(results):
    # The README's "Results" paragraph types three numbers in; they are read from it here and recomputed.
    import re
    from pathlib import Path

    text = " ".join((Path(__file__).parents[2] / "README.md").read_text().split())
    found = re.search(r"final translation error by about (\d+)x for about (\d+)x the orientation error", text)
    within = re.search(r"detects both crossings of Trajectory 2 within (\d+) ms of the paper's times", text)
    assert found and within, "the README's Results paragraph changed: update this test with it"
    dls, wdls = results["traj1-dls"].summary, results["traj1-wdls"].summary
    assert round(dls.final_translation_error_m / wdls.final_translation_error_m) == int(found[1])
    assert round(wdls.final_orientation_error_rad / dls.final_orientation_error_rad) == int(found[2])
    crossings = results["traj2-a"].summary.sigma_crossings_s
    assert len(crossings) == 2  # the paper's, at about 0.15 s and 0.37 s
    assert max(abs(crossings[0] - 0.15), abs(crossings[1] - 0.37)) <= int(within[1]) / 1000 + 1e-9
