"""Every verdict of docs/results.md is rendered from one table of stated rules, under both readings of the feedback."""

from __future__ import annotations

import pytest

from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.studies.paper_numbers import expected_outcome
from irb_drake.studies.paper_report import build_report
from irb_drake.studies.reproduce import desired_path_sigma6_of, reproduction_cases, run_all
from irb_drake.studies.verdicts import CRITERIA, JUDGE, VERDICTS


@pytest.fixture(scope="module")
def report():
    results = run_all(reproduction_cases(), progress=lambda line: None)
    return build_report(results, desired_path_sigma6_of(results))


def _row(rows, case, quantity):
    (found,) = [r for r in rows if r.case == case and r.quantity == quantity]
    return found


def test_each_verdict_is_the_worst_of_the_rules_it_names(report):
    for row in [*report.rows, *report.shaped_rows]:
        assert row.parts, row.quantity
        assert all(name in CRITERIA and name in JUDGE for name, _ in row.parts)
        assert row.verdict == max((v for _, v in row.parts), key=VERDICTS.index), row


def test_the_rows_the_bands_misjudged_are_judged_by_them(report):
    saturation = _row(report.rows, "T1 DLS + feedback", "saturation")
    assert saturation.verdict == "same magnitude" and ("interval", "same magnitude") in saturation.parts
    wdls = _row(report.rows, "T1 WDLS + feedback", "joint speeds, error")
    assert wdls.verdict == "differs" and ("absent", "differs") in wdls.parts  # it saturates, the paper's does not
    estimate = _row(report.rows, "T1 feedback", "sigma6 estimate outside the singular region")
    assert estimate.verdict == "differs"  # against the arm's own sigma6 the estimate is good with and without


def test_the_other_reading_replaces_only_the_feedback_rows(report):
    shaped = report.shaped_reading()
    assert len(shaped) == len(report.rows)
    changed = {(a.case, a.quantity) for a, b in zip(report.rows, shaped, strict=True) if a is not b}
    assert changed == {(r.case, r.quantity) for r in report.shaped_rows}
    assert _row(shaped, "T1 WDLS + feedback", "joint speeds, error").verdict == "agrees"  # feasible when shaped
    assert _row(shaped, "T1 DLS + feedback", "saturation").verdict == "differs"  # and DLS no longer saturates


@pytest.mark.parametrize(
    ("name", "values", "verdict"),
    [
        ("interval", ((0.492, 0.708), (0.6, 0.8)), "same magnitude"),
        ("interval", ((0.58, 0.79), (0.6, 0.8)), "agrees"),
        ("absent", (True,), "differs"),
        ("lower", (1.07,), "differs"),
        ("lower", (2.1,), "agrees"),
        ("missed", (13.5, False), "agrees"),
        ("missed", (13.5, True), "differs"),
        ("contrast", (0.3,), "differs"),
    ],
)
def test_the_rules_give_the_verdicts_they_state(name, values, verdict):
    assert JUDGE[name](*values) == verdict


def test_every_case_left_short_of_its_pose_says_what_the_paper_reports():
    for name in ("traj1-dls", "traj1-wdls", "traj2-a", "traj2-b"):
        assert expected_outcome(BUILTIN_CASES[name]).startswith("expected: the paper reports "), name
    assert "a little smaller than case a)'s" in expected_outcome(BUILTIN_CASES["traj2-b"])


def test_the_page_states_every_rule_and_both_tallies():
    from pathlib import Path

    page = (Path(__file__).parents[2] / "docs" / "results.md").read_text()
    for name, text in CRITERIA.items():
        assert f"| {name} | {text} |" in page
    assert "| K = 12 I, eqs. 25-26 (the table above) |" in page and "| the shaped gain of eq. 27 |" in page
