"""The soak, shortened: a few thousand cycles of singularity-seeking teleoperation."""

from __future__ import annotations

import numpy as np
import pytest

from irb_drake.model.kinematics import jacobian, shoulder_singularity_function
from irb_drake.model.robot import IRB2000
from irb_drake.studies.soak import run_soak, soak_figure_rows, soak_markdown, soak_passed
from irb_drake.systems.singularity_seeking_command import TARGET_KINDS, singular_target


@pytest.mark.parametrize("kind", TARGET_KINDS)
def test_seeking_targets_are_singular_and_in_range(kind):
    for i in range(10):
        q = singular_target(np.random.default_rng([7, i]), kind)
        assert (q >= IRB2000.lower_limits).all() and (q <= IRB2000.upper_limits).all()
        sigma = np.linalg.svd(jacobian(q), compute_uv=False)
        if kind in ("wrist", "both"):
            assert q[4] == 0.0
        if kind in ("shoulder", "both"):
            assert abs(shoulder_singularity_function(q)) < 1e-12
        if kind != "random":
            assert sigma[-1] < 1e-9
        if kind == "both":
            assert sigma[-2] < 1e-9


def test_short_soak_crosses_singularities_and_passes_its_checks():
    report = run_soak(3000, seed=0, progress=lambda line: None)
    f = report.figures
    assert soak_passed(f) == [], f
    assert f["wrist_singularity_visits"] >= 2 and f["shoulder_singularity_visits"] >= 1
    assert f["cycles_near_singular"] > 50
    assert f["faults"] == 0
    rows = dict(soak_figure_rows(report, 0))
    assert rows["cycles (simulated time)"].startswith("3,000 ") and rows["estimates never negative"] == "yes"
    page = soak_markdown(report, 0)  # every field of the template filled, the verdict and the rows in it
    assert "$" not in page and "**passed**" in page
    assert all(f"| {figure} | {value} |" in page for figure, value in rows.items())
