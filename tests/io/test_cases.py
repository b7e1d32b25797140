"""Case definitions: built-ins, TOML files, and the one-line errors for bad input."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from irb_drake.errors import InputError
from irb_drake.io.cases import BUILTIN_CASES, Case, case_from_dict, load_case
from irb_drake.io.parameters import IKParameters

GOOD = {
    "name": "my-case",
    "q0": [0.0, 0.2618, -1.5708, 0.0, 0.15, 0.0],
    "dp": [0.18, 0.45, -0.45],
    "duration": 1.5,
    "blend": 0.2,
    "ik": {
        "scheme": "wdls",
        "epsilon": 0.04,
        "lambda_max": 0.04,
        "w_min": 0.1,
        "feedback_gain": 0.0,
        "estimator": "two",
    },
}

TOML = (Path(__file__).parents[1] / "fixtures" / "my_case.toml").read_text()  # the example of the README


def with_change(path: str, value):
    data = {**GOOD, "ik": dict(GOOD["ik"])}
    target = data
    keys = path.split(".")
    for key in keys[:-1]:
        target = target[key]
    if value is DELETE:
        del target[keys[-1]]
    else:
        target[keys[-1]] = value
    return data


DELETE = object()


def test_builtin_cases_have_the_papers_values():
    assert set(BUILTIN_CASES) == {"traj1-dls", "traj1-wdls", "traj1-dls-fb", "traj1-wdls-fb", "traj2-a", "traj2-b"}
    t1 = BUILTIN_CASES["traj1-wdls"]
    assert t1.q0 == pytest.approx((0, math.pi / 12, -math.pi / 2, 0, 0.15, 0))
    assert t1.dp == (0.18, 0.45, -0.45) and t1.duration == 1.5 and t1.blend == 0.2
    assert t1.ik == IKParameters(scheme="wdls", epsilon=0.04, lambda_max=0.04, w_min=0.1)
    assert BUILTIN_CASES["traj1-dls-fb"].ik.feedback_gain == 12.0
    t2b = BUILTIN_CASES["traj2-b"]
    assert t2b.q0 == pytest.approx((0, 0.7893, -math.pi / 2, math.pi / 2, -0.05, 0))
    assert t2b.dp == (0.1, 0.1, 0.0) and t2b.duration == 1.0 and t2b.blend == 0.15
    assert t2b.ik.estimator == "one" and BUILTIN_CASES["traj2-a"].ik.estimator == "two"


def test_toml_file_round_trip(tmp_path):
    path = tmp_path / "my.toml"
    path.write_text(TOML)
    case = load_case(str(path))
    assert case == case_from_dict(GOOD)
    assert case.to_dict()["ik"]["scheme"] == "wdls"
    assert case_from_dict(case.to_dict()) == case


def test_missing_ik_fields_take_the_documented_defaults():
    case = case_from_dict(with_change("ik", {"scheme": "dls"}))
    assert case.ik == IKParameters(scheme="dls")


@pytest.mark.parametrize(
    ("change", "value", "field"),
    [
        ("name", DELETE, "name"),
        ("q0", DELETE, "q0"),
        ("ik", DELETE, "ik"),
        ("ik.scheme", DELETE, "ik.scheme"),
        ("color", "red", "color"),
        ("ik.lamda_max", 0.1, "ik.lamda_max"),
        ("name", "has space", "name"),
        ("name", 3, "name"),
        ("q0", [0.0, 0.2, -1.5, 0.0, 0.15], "q0"),
        ("q0", "0 0 0 0 0 0", "q0"),
        ("q0", [0.0, 0.2, -1.5, 0.0, math.nan, 0.0], "q0[4]"),
        ("q0", [0.0, 0.2, -1.5, 0.0, "x", 0.0], "q0[4]"),
        ("q0", [0.0, 0.2, -1.5, 0.0, 2.5, 0.0], "q0"),
        ("q0", [0.0, 0.2, -0.2, 0.0, 0.1, 0.0], "q0"),
        ("dp", [0.1, 0.2], "dp"),
        ("dp", [0.1, 0.2, math.inf], "dp[2]"),
        ("dp", [0.1, 0.2, 1e300], "dp[2]"),
        ("duration", 0.0, "duration"),
        ("duration", -1.0, "duration"),
        ("duration", 0.3, "duration"),  # <= 2 * blend
        ("duration", 1e9, "duration"),
        ("duration", True, "duration"),
        ("blend", 0.0, "blend"),
        ("blend", "0.2", "blend"),
        ("ik.scheme", "pinv", "ik.scheme"),
        ("ik.epsilon", 0.0, "ik.epsilon"),
        ("ik.epsilon", -0.1, "ik.epsilon"),
        ("ik.lambda_max", -0.01, "ik.lambda_max"),
        ("ik.w_min", -0.1, "ik.w_min"),
        ("ik.w_min", 1.5, "ik.w_min"),
        ("ik.feedback_gain", -1.0, "ik.feedback_gain"),
        ("ik.feedback_gain", 1000.0, "ik.feedback_gain"),
        ("ik.estimator", "three", "ik.estimator"),
        ("ik", "dls", "ik"),
        ("ik.gain_shaping", 1, "ik.gain_shaping"),
    ],
)
def test_invalid_fields_are_rejected_with_their_name(change, value, field):
    with pytest.raises(InputError) as err:
        case_from_dict(with_change(change, value))
    assert err.value.field == field
    assert str(err.value).startswith(f"{field}: ")
    assert "\n" not in str(err.value)


def test_q0_error_names_the_joint_and_its_range():
    with pytest.raises(InputError, match=r"joint 5 is 2.5 rad, outside its range \[-2, 2\] rad"):
        case_from_dict(with_change("q0", [0.0, 0.2, -1.5, 0.0, 2.5, 0.0]))


def test_unknown_case_and_bad_files(tmp_path):
    with pytest.raises(InputError, match="unknown case 'nope'"):
        load_case("nope")
    with pytest.raises(InputError, match="no such case file"):
        load_case(str(tmp_path / "missing.toml"))
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [unclosed\n")
    with pytest.raises(InputError, match="not valid TOML"):
        load_case(str(bad))
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00name")
    with pytest.raises(InputError, match="not UTF-8"):
        load_case(str(binary))


def test_case_is_immutable_and_replace_validates():
    case = BUILTIN_CASES["traj1-dls"]
    with pytest.raises(AttributeError):
        case.duration = 2.0
    assert case.replace(duration=2.0).duration == 2.0
    with pytest.raises(InputError):
        case.replace(blend=5.0)
    assert isinstance(case, Case)
