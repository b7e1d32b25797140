"""The sweep's grid options: checked whole, before anything is allocated, named as the user typed them."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from irb_drake.cli import main
from irb_drake.errors import InputError
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.io.outputs import write_tree
from irb_drake.sim.simulation import run_case
from irb_drake.studies.sweep import MAX_GRID_COUNT, parse_grid, run_sweep, sweep_writers


@pytest.mark.parametrize("count", [10**8, 10**15])
def test_a_huge_count_is_refused_before_it_is_allocated(count):
    tracemalloc.start()
    try:
        with pytest.raises(InputError, match=f"^--epsilon: count must be in \\[1, {MAX_GRID_COUNT}\\]"):
            parse_grid(f"0.01:0.12:{count}", "epsilon")
        assert tracemalloc.get_traced_memory()[1] < 1 << 20
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize(
    ("name", "text", "words"),
    [
        ("epsilon", "nan:0.1:3", "start and stop must be finite numbers"),
        ("epsilon", "1e400:0.1:2", "start and stop must be finite numbers"),
        ("epsilon", "-1:0.1:3", "-1: must be >= "),
        ("lambda_max", "-1:0.1:3", "-1: must be >= 0"),
    ],
)
def test_a_bad_value_is_named_by_its_option(name, text, words):
    with pytest.raises(InputError, match=f"^--{name.replace('_', '-')}: ") as err:
        parse_grid(text, name)
    assert words in str(err.value)


def test_a_valid_grid_is_the_evenly_spaced_values():
    assert list(parse_grid("0.02:0.06:3", "epsilon")) == pytest.approx([0.02, 0.04, 0.06])


def test_sweep_points_match_single_runs(tmp_path):
    grid = {"epsilon": np.array([0.04]), "lambda_max": np.array([0.0, 0.04]), "w_min": np.array([0.1, 1.0])}
    points, wall = run_sweep(grid=grid)
    assert len(points) == 4 and wall > 0
    paper = next(p for p in points if p.lambda_max == 0.04 and p.w_min == 0.1)
    reference = run_case(BUILTIN_CASES["traj1-wdls"]).summary
    assert paper.final_translation_error_m == pytest.approx(reference.final_translation_error_m, abs=1e-9)
    assert paper.peak_joint_speed_rad_s == pytest.approx(max(reference.peak_joint_speed_rad_s), abs=1e-9)
    undamped = next(p for p in points if p.lambda_max == 0.0 and p.w_min == 1.0)
    assert undamped.peak_speed_fraction_of_limit == pytest.approx(1.0)  # the plain inverse saturates
    files = write_tree(tmp_path / "sweep", sweep_writers(points, "test"))
    assert [f.name for f in files] == ["sweep_traj1.csv", "sweep_traj1.png"]
    assert len((tmp_path / "sweep" / "sweep_traj1.csv").read_text().splitlines()) == 5


def test_sweep_grid_option_errors():
    np.testing.assert_allclose(parse_grid("0.01:0.05:5", "epsilon"), [0.01, 0.02, 0.03, 0.04, 0.05])
    with pytest.raises(InputError, match="--lambda-max: must be start:stop:count"):
        parse_grid("0.1:0.2", "lambda_max")
    with pytest.raises(InputError, match="count must be in"):
        parse_grid("0:1:0", "w_min")
    assert main(["sweep", "--epsilon", "a:b:c"]) == 2


def test_two_sweeps_write_identical_csvs(tmp_path, capsys):
    # lambda_max = 0 and w_min = 0: the plain inverse through the wrist singularity, where rounding matters most
    grid = ["--epsilon", "0.02:0.03:2", "--lambda-max", "0:0:1", "--w-min", "0:0:1"]
    for name in ("a", "b"):
        assert main(["sweep", *grid, "--out", str(tmp_path / name)]) == 0
    a, b = ((tmp_path / name / "sweep_traj1.csv").read_bytes() for name in ("a", "b"))
    assert a == b and len(a.splitlines()) == 3
