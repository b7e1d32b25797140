"""The irb-drake command line: runs, output files, exit codes and error lines."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from irb_drake.cli import main
from irb_drake.io.log_signals import LOGGED_SIGNALS
from tests.io.test_cases import TOML

SUMMARY_FIELDS = {
    "case",
    "steps",
    "final_translation_error_m",
    "final_orientation_error_rad",
    "peak_joint_speed_rad_s",
    "saturation_intervals_s",
    "min_sigma6",
    "time_of_min_sigma6_s",
    "sigma_crossings_s",
    "max_sigma6_estimate_error",
    "joint_displacement_rad",
}


def test_run_builtin_writes_summary_and_log(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "traj2-a", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_FIELDS <= set(summary)
    assert summary["case"] == "traj2-a" and summary["steps"] == 84
    assert len(summary["peak_joint_speed_rad_s"]) == 6 and len(summary["joint_displacement_rad"]) == 6
    with np.load(out / "log.npz") as log:
        assert set(log.files) == {"t", "joint_names", *LOGGED_SIGNALS}
        assert log["joint_names"].tolist() == [f"joint_{j}" for j in range(1, 7)] == summary["joint_names"]
        assert log["q"].shape == (85, 6)
        for flag in ("speed_saturated", "range_clamped"):
            assert log[flag].dtype == bool and log[flag].shape == (85, 6)
        for flag in ("estimate_crossing", "damping_fallback"):
            assert log[flag].dtype == bool and log[flag].shape == (85,)
        assert log["fault"].dtype == np.int64 and log["fault"].shape == (85,)
        for scalar in ("damping", "wrist_weight", "feedback_shaping"):
            assert log[scalar].dtype == np.float64 and log[scalar].shape == (85,)
        assert log["estimate_crossing"].sum() == 2  # traj2-a's two crossings
        np.testing.assert_allclose(log["q"][-1] - log["q"][0], summary["joint_displacement_rad"])
    printed = capsys.readouterr().out
    assert "traj2-a: 84 steps" in printed and "summary.json" in printed
    assert "target not reached: 0.0347 m" in printed  # no feedback: the drift stays
    assert sorted(p.name for p in out.iterdir()) == [".irb-drake", "log.npz", "run.png", "summary.json"]


def test_run_prints_small_numbers_in_scientific_notation_and_how_far_it_ends_from_the_paper(tmp_path, capsys):
    """Trajectory 1 with WDLS: its smallest sigma6 (3e-5) is not printed as 0.0000, and the line under "target not
    reached" gives this run's errors over the paper's (0.0025 m and 0.12 rad, Section V), from summary.json; the
    run writes its figure.  Fails before the fix: "smallest sigma6 0.0000", no ratio, no figure."""
    out = tmp_path / "r"
    assert main(["run", "traj1-wdls", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    printed = capsys.readouterr().out
    assert f"smallest sigma6 {summary['min_sigma6']:.3g} at" in printed and "e-05" in f"{summary['min_sigma6']:.3g}"
    t, o = summary["final_translation_error_m"] / 0.0025, summary["final_orientation_error_rad"] / 0.12
    assert f"this run's are {t:.2g} and {o:.2g} times those" in printed
    assert (out / "run.png").read_bytes().startswith(b"\x89PNG")
    assert main(["run", "traj1-wdls", "--no-figure", "--out", str(out), "--force"]) == 0
    assert not (out / "run.png").exists() and (out / "summary.json").is_file()


def test_run_toml_case(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(TOML.replace("duration = 1.5", "duration = 0.5"))
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 0
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["case"] == "my-case"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run", "nope", "--out", "never"], "error: case: unknown case 'nope'"),
        (["run"], "error: arguments: "),
        (["fly"], "error: arguments: "),
    ],
)
def test_bad_arguments_exit_2_with_one_error_line(tmp_path, args, message):
    proc = subprocess.run([sys.executable, "-m", "irb_drake.cli", *args], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(message), proc.stderr
    assert "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_invalid_toml_exits_2_and_writes_nothing(tmp_path, capsys):
    path = tmp_path / "case.toml"
    path.write_text(TOML.replace("w_min = 0.1", "w_min = 3.0"))
    out = tmp_path / "o"
    assert main(["run", str(path), "--out", str(out)]) == 2
    assert capsys.readouterr().err.strip() == "error: ik.w_min: must be <= 1, got 3"
    assert not out.exists()


def test_summary_json_round_trips_and_is_the_documented_table(tmp_path):
    import dataclasses
    import re
    from pathlib import Path

    from irb_drake.analysis.summary import RunSummary
    from irb_drake.io.cases import BUILTIN_CASES
    from irb_drake.io.run_files import write_run
    from irb_drake.sim.simulation import run_case

    result = run_case(BUILTIN_CASES["traj2-b"])
    write_run(result, tmp_path / "run")
    assert RunSummary.from_json((tmp_path / "run" / "summary.json").read_text()) == result.summary
    readme = (Path(__file__).resolve().parents[2] / "docs" / "cli.md").read_text()
    table = readme.split("### summary.json")[1].split("###")[0]
    documented = {
        name
        for row in table.splitlines()
        if row.startswith("| `")
        for name in re.findall(r"`(\w+)`", row.split("|")[1])
    }
    assert documented == {f.name for f in dataclasses.fields(RunSummary)}
    with pytest.raises(ValueError, match="not a run summary"):
        RunSummary.from_dict({"case": "x"})
