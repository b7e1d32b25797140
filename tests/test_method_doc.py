"""docs/method.md states the kinematic table of the code: every number of its table is checked here."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from irb_drake.model.kinematics import elbow_singular_q3
from irb_drake.model.robot import IRB2000

METHOD = (Path(__file__).resolve().parent.parent / "docs" / "method.md").read_text()


def number(text: str) -> float:
    text = text.strip()
    sign = -1.0 if text.startswith("-") else 1.0
    text = text.lstrip("-")
    if "pi" in text:
        numerator, _, denominator = text.partition("/")
        return sign * math.pi * (float(numerator.replace("pi", "") or 1.0)) / float(denominator or 1.0)
    return sign * float(text)


def table_rows() -> list[list[str]]:
    block = METHOD.split("<!-- table: kinematics")[1].split("\n\n")[0]
    rows = [line for line in block.splitlines() if re.match(r"^\| \d ", line)]
    return [[cell.strip() for cell in row.strip("|").split("|")] for row in rows]


def test_the_documented_table_is_the_codes_table():
    rows = table_rows()
    assert [int(r[0]) for r in rows] == [1, 2, 3, 4, 5, 6]
    for row, dh, lo, hi, speed in zip(
        rows, IRB2000.dh, IRB2000.q_min_rad, IRB2000.q_max_rad, IRB2000.qdot_max_rad_s, strict=True
    ):
        a, alpha, d, offset, joint_range, limit = row[1:]
        assert number(a) == pytest.approx(dh.a_m, abs=1e-12)
        assert number(alpha) == pytest.approx(dh.alpha_rad, abs=1e-12)
        assert number(d) == pytest.approx(dh.d_m, abs=1e-12)
        assert number(offset) == pytest.approx(dh.theta_offset_rad, abs=1e-12)
        low, high = joint_range.split("..")
        assert (number(low), number(high)) == pytest.approx((lo, hi), abs=1e-12)
        assert number(limit) == pytest.approx(speed, abs=1e-12)


def test_the_documented_elbow_singularity_is_where_the_code_finds_it():
    q3 = float(re.search(r"at `q3` of about (-?[\d.]+) rad", METHOD).group(1))
    roots = elbow_singular_q3()
    assert q3 == pytest.approx(roots[0], abs=5e-4)
    assert not any(IRB2000.q_min_rad[2] <= r <= IRB2000.q_max_rad[2] for r in roots)


def test_the_documented_speed_of_joints_1_to_3_in_degrees():
    assert np.degrees(IRB2000.qdot_max_rad_s[0]) == pytest.approx(115.0, abs=0.2)


def test_the_documented_candidates_are_the_fits_grid():
    from irb_drake.studies.reconstruction_fit import CANDIDATES, SERVO_CANDIDATES

    block = METHOD.split("<!-- candidates")[1].split("\n\n")[0]
    lines = [line for line in block.splitlines() if line.startswith("- ")]
    for line, values in zip(lines, CANDIDATES.values(), strict=False):
        listed = line.split(":", 1)[1].split("(")[0]
        assert [float(x) for x in listed.split(",")] == list(values), line
    assert lines[3] == "- servo: " + ", ".join(
        {"ideal": "ideal", "delay": "a delay of 1 period", "first_order": "a first-order lag of 24 ms"}[s.model]
        for s in SERVO_CANDIDATES
    )
    assert [s.delay_periods or s.time_constant_s for s in SERVO_CANDIDATES[1:]] == [1, 0.024]
