"""What a run's records hold: parameters as floats, the MAT log with the joint names, the summary's line on the
paper, and a progress callback that can interrupt the run.
"""

from __future__ import annotations

import numpy as np
import pytest

from irb_drake.cli import main


def test_integer_parameters_are_stored_as_floats():
    from irb_drake.io.parameters import IKParameters

    p = IKParameters(epsilon=1, feedback_gain=12)
    assert type(p.epsilon) is float and type(p.feedback_gain) is float


def test_log_mat_has_the_joint_names(tmp_path):
    from scipy.io import loadmat

    from irb_drake.io.cases import BUILTIN_CASES
    from irb_drake.io.run_files import write_run
    from irb_drake.sim.simulation import run_case

    write_run(run_case(BUILTIN_CASES["traj2-a"].replace(duration=0.4)), tmp_path / "r", formats=("mat",))
    names = loadmat(tmp_path / "r" / "log.mat")["joint_names"]
    assert [str(np.squeeze(x)) for x in np.ravel(names)] == [f"joint_{j}" for j in range(1, 7)]


def test_the_main_commands_summary_says_what_the_paper_reports_for_the_case(tmp_path, capsys):
    from irb_drake.studies.paper_numbers import PAPER

    assert main(["run", "traj1-wdls", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    expected = PAPER["traj1-wdls"]
    assert f"expected: the paper reports {expected['e_t']:g} m and {expected['e_o']:g} rad for this case" in out


def test_a_run_on_a_terminal_shows_its_progress_and_stays_interruptible(monkeypatch):
    from irb_drake.io.cases import BUILTIN_CASES
    from irb_drake.sim.simulation import run_case

    calls = []
    result = run_case(BUILTIN_CASES["traj2-a"], progress=lambda t, end: calls.append((t, end)))
    assert [round(t, 6) for t, _ in calls] == [0.25, 0.5, 0.75, 1.0] and {round(e, 6) for _, e in calls} == {1.014}
    np.testing.assert_array_equal(result.logs["q"], run_case(BUILTIN_CASES["traj2-a"]).logs["q"])

    def interrupt(t, end):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_case(BUILTIN_CASES["traj2-a"], progress=interrupt)
