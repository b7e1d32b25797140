"""Bad input at every edge: one escaped line, exit 2, nothing written; and no numpy warnings on valid runs."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from irb_drake.cli import main
from irb_drake.control.faults import FAULT_NAMES, MAX_LINEAR_SPEED_M_S
from irb_drake.errors import MAX_ECHO_CHARS, InputError
from irb_drake.io.cases import MAX_CASE_FILE_BYTES, case_from_dict, load_case_file
from irb_drake.io.parameters import IKParameters
from irb_drake.sim.simulation import run_case
from irb_drake.systems.damped_least_squares_ik import DampedLeastSquaresIK
from irb_drake.systems.joint_increment_servo import JointIncrementServo
from tests.io.test_cases import GOOD, TOML, with_change


def run_cli(args, capsys):
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err.splitlines()


def assert_one_error_line(lines, prefix="error: "):
    assert len(lines) == 1, lines
    assert lines[0].startswith(prefix), lines
    assert all(c.isprintable() for c in lines[0]), lines[0]


# --- escaping: an error is exactly one line ------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        'name = "x"\n"evil\\nerror: injected: fake" = 1\n',  # a key that would forge a second error line
        'name = "x"\n"\\u001b[31mred" = 1\n',  # a terminal escape sequence
        'name = "x"\n"\\u202eright-to-left" = 1\n',  # a bidi override
        'name = "bad\\nname"\nq0 = [0, 0.2, -1.5, 0, 0.1, 0]\ndp = [0, 0, 0]\nduration = 1.0\nblend = 0.1\n'
        '[ik]\nscheme = "dls"\n',
    ],
)
def test_user_text_in_errors_is_escaped_onto_one_line(tmp_path, capsys, text):
    path = tmp_path / "case.toml"
    path.write_text(text)
    code, _, err = run_cli(["run", str(path), "--out", str(tmp_path / "o")], capsys)
    assert code == 2
    assert_one_error_line(err)
    assert "\x1b" not in err[0] and "\u202e" not in err[0]
    assert not (tmp_path / "o").exists()


def test_an_unknown_ik_key_is_escaped_onto_one_line(tmp_path, capsys):
    path = tmp_path / "case.toml"
    path.write_text(TOML + '"\\nerror: injected" = 1\n')  # a key of the [ik] table
    code, _, err = run_cli(["run", str(path)], capsys)
    assert code == 2
    assert err == [
        "error: ik.'\\nerror: injected': unknown field; allowed: "
        + ", ".join(f.name for f in dataclasses.fields(IKParameters))
    ]


def test_long_user_text_is_cut(tmp_path, capsys):
    path = tmp_path / "case.toml"
    path.write_text(TOML.replace('name = "my-case"', f'name = "{"x" * 100_000}"'))
    code, _, err = run_cli(["run", str(path)], capsys)
    assert code == 2
    assert_one_error_line(err, "error: name: ")
    assert len(err[0]) < 3 * MAX_ECHO_CHARS + 100 and "(100000 characters)" in err[0]


def test_a_case_file_over_the_size_limit_is_refused_before_parsing(tmp_path, capsys):
    path = tmp_path / "big.toml"
    path.write_text(TOML + "# " + "x" * MAX_CASE_FILE_BYTES + "\n")
    code, _, err = run_cli(["run", str(path)], capsys)
    assert code == 2
    assert_one_error_line(err, "error: case: ")
    assert f"larger than the limit of {MAX_CASE_FILE_BYTES} bytes" in err[0]


def test_a_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + TOML.encode())
    assert load_case_file(path) == case_from_dict(GOOD)


# --- numbers -------------------------------------------------------------------------------------

HUGE = 10**400


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ("duration", "duration"),
        ("blend", "blend"),
        ("q0", "q0[2]"),
        ("dp", "dp[0]"),
        ("ik.epsilon", "ik.epsilon"),
        ("ik.lambda_max", "ik.lambda_max"),
        ("ik.feedback_gain", "ik.feedback_gain"),
    ],
)
def test_huge_integers_are_input_errors(change, field):
    value = HUGE
    if change == "q0":
        value = [0, 0.2, HUGE, 0, 0.1, 0]
    elif change == "dp":
        value = [HUGE, 0, 0]
    with pytest.raises(InputError) as err:
        case_from_dict(with_change(change, value))
    assert err.value.field == field
    assert "integer of 401 digits" in str(err.value)


def test_huge_integers_in_parameters_and_options(capsys):
    with pytest.raises(InputError, match=r"ik\.w_min: must be a finite number, got an integer of 401 digits"):
        IKParameters(w_min=HUGE)
    code, _, err = run_cli(["soak", "--cycles", str(HUGE)], capsys)
    assert code == 2
    assert_one_error_line(err, "error: --cycles: ")


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("q0", [0.9900001, 0.2, -1.5, 0, 0.1, 0], "joint 1 is 0.9900001 rad, outside its range [-0.99, 0.99] rad"),
        ("ik.w_min", 1.0000001, "must be <= 1, got 1.0000001"),
        ("dp", [10.000000001, 0, 0], "must be <= 10 m, got 10.000000001"),
    ],
)
def test_messages_print_enough_digits_to_tell_the_value_from_the_bound(field, value, message):
    with pytest.raises(InputError) as err:
        case_from_dict(with_change(field, value))
    assert message in str(err.value)


def test_soak_seed_must_be_a_valid_seed(capsys):
    code, _, err = run_cli(["soak", "--cycles", "10", "--seed", "-1"], capsys)
    assert code == 2
    assert err == ["error: --seed: must be in [0, 9223372036854775807], got -1"]


def test_an_absurd_desired_motion_is_refused_at_load_with_its_speed_and_the_limit():
    with pytest.raises(InputError) as err:
        case_from_dict({**with_change("dp", [10, -10, 10]), "duration": 1.0, "blend": 0.2})
    speed = math.sqrt(300) / 0.8
    assert err.value.field == "dp"
    assert f"{speed:.3g} m/s" in err.value.message and f"{MAX_LINEAR_SPEED_M_S:g} m/s" in err.value.message


def test_the_smallest_epsilon_runs_without_numpy_warnings():
    with pytest.raises(InputError, match=r"ik\.epsilon: must be >= 1e-06"):
        IKParameters(epsilon=5e-324)
    case = case_from_dict(with_change("ik.epsilon", 1e-6)).replace(duration=0.5, blend=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        summary = run_case(case).summary
    assert summary.fault_count == 0


# --- the controller and the servo at start-up ----------------------------------------------------


@pytest.mark.parametrize(
    "q",
    [
        [math.nan] * 6,
        [0.0, 0.2, -1.5, math.inf, 0.1, 0.0],
        [1e308] * 6,
        [0.0, 0.2, -1.5, 0.0, 2.9, 0.0],  # finite, outside joint 5's range by more than the margin
    ],
)
def test_the_controller_starts_on_bad_joint_positions_with_a_fault_and_zero_increments(q):
    builder = DiagramBuilder()
    controller = builder.AddSystem(DampedLeastSquaresIK(IKParameters()))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    sub = controller.GetMyMutableContextFromRoot(context)
    controller.GetInputPort("joint_positions").FixValue(sub, np.array(q))
    controller.GetInputPort("desired_position").FixValue(sub, np.array([0.0, 0.9, 0.8]))
    controller.GetInputPort("desired_orientation").FixValue(sub, np.eye(3).ravel())
    controller.GetInputPort("desired_velocity").FixValue(sub, np.zeros(6))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulator = Simulator(diagram, context)
        simulator.Initialize()  # runs the initialization event: no LinAlgError from an SVD of NaN
        simulator.AdvanceTo(0.05)
    fault = int(controller.GetOutputPort("fault").Eval(sub)[0])
    finite = np.isfinite(q).all()
    expected = "joint_positions_out_of_range" if finite else "joint_positions_not_finite"
    assert fault == FAULT_NAMES[expected]
    np.testing.assert_array_equal(controller.GetOutputPort("joint_increments").Eval(sub), np.zeros(6))
    estimate = controller.estimate(sub)
    assert np.isfinite(estimate.as_vector()).all()


@pytest.mark.parametrize("port", ["joint_positions", "desired_position", "desired_orientation", "desired_velocity"])
def test_huge_values_at_a_controller_port_fault_without_numpy_warnings(port):
    controller = DampedLeastSquaresIK(IKParameters())
    context = controller.CreateDefaultContext()
    values = {
        "joint_positions": np.array([0.0, 0.2, -1.5, 0.0, 0.1, 0.0]),
        "desired_position": np.array([0.0, 0.9, 0.8]),
        "desired_orientation": np.eye(3).ravel(),
        "desired_velocity": np.zeros(6),
    }
    for name, value in values.items():
        controller.GetInputPort(name).FixValue(context, value)
    Simulator(controller, context).Initialize()  # the estimate from a full SVD at the good start
    controller.GetInputPort(port).FixValue(context, np.full_like(values[port], 1e308))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        increments = controller.GetOutputPort("joint_increments").Eval(context)
        fault = int(controller.GetOutputPort("fault").Eval(context)[0])
    assert fault != 0
    np.testing.assert_array_equal(increments, np.zeros(6))


@pytest.mark.parametrize(
    ("q0", "message"),
    [
        ([0.0, 0.2, -1.5, 0.0, 0.1], "q0: must have 6 elements, got 5"),
        ([0.0, 0.2, -1.5, 0.0, math.nan, 0.0], "q0[4]: must be finite, got nan"),
        ([0.0, 0.2, -1.5, 0.0, 0.1, 3.5], "q0: joint 6 is 3.5 rad, outside its range [-3.14, 3.14] rad"),
    ],
)
def test_the_servo_validates_its_initial_positions(q0, message):
    with pytest.raises(InputError) as err:
        JointIncrementServo(np.array(q0))
    assert str(err.value) == message
    assert isinstance(err.value, ValueError)


def test_a_run_that_faulted_exits_non_zero_with_the_fault_summary(tmp_path, capsys, monkeypatch):
    # The loader refuses the motion that the controller would fault on; lift that check to get a faulted run.
    import irb_drake.io.cases

    monkeypatch.setattr(irb_drake.io.cases, "MAX_LINEAR_SPEED_M_S", math.inf)
    path = tmp_path / "fast.toml"
    path.write_text(
        TOML.replace("dp = [0.18, 0.45, -0.45]", "dp = [10, -10, 10]").replace("duration = 1.5", "duration = 1.0")
    )
    code, out, err = run_cli(["run", str(path), "--out", str(tmp_path / "o")], capsys)
    assert code == 1
    assert "FAULT" in out and "desired_velocity_absurd" in out
    assert_one_error_line(err, "error: run: ")
    assert (tmp_path / "o" / "summary.json").exists()  # the faulted run's data is kept for diagnosis
