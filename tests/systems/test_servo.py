"""The servo models: each checked against its definition written here, in Drake's Simulator.

The ideal servo is the default and leaves every run bitwise as it was (the
Diagram-equals-batch tests of tests/control/test_cycle.py); the first-order lag is
checked against the closed-form sampled response of ``tau qdot + q = r``; the
delay against the commands it received D periods earlier.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from irb_drake.io.cases import BUILTIN_CASES, case_from_dict
from irb_drake.io.servo_spec import ServoSpec
from irb_drake.loop.batch import simulate_batch
from irb_drake.model.robot import CONTROL_PERIOD_S as T
from irb_drake.model.robot import IRB2000
from irb_drake.sim.simulation import run_case
from irb_drake.systems import JointIncrementServo
from tests.conftest import assert_case_file_refused

Q0 = np.array([0.0, 0.2, -1.5, 0.0, 0.5, 0.0])


def _servo_alone(servo: ServoSpec, increment: np.ndarray, steps: int) -> dict[str, np.ndarray]:
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource(increment))
    plant = builder.AddSystem(JointIncrementServo(Q0, servo=servo))
    builder.Connect(source.get_output_port(), plant.GetInputPort("joint_increments"))
    logs = {
        name: LogVectorOutput(plant.GetOutputPort(name), builder, T) for name in ("joint_positions", "speed_saturated")
    }
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo((steps + 0.5) * T)
    context = simulator.get_context()
    return {name: log.FindLog(context).data().T for name, log in logs.items()}


def test_the_first_order_servo_follows_a_ramped_setpoint_as_the_lag_equation_says():
    tau, delta = 0.05, np.array([0.001, -0.002, 0.0005, 0.003, -0.001, 0.002])  # far below the speed limits
    q = _servo_alone(ServoSpec("first_order", time_constant_s=tau), delta, 40)["joint_positions"]
    a = math.exp(-T / tau)
    for k in range(len(q)):
        # r[j] = q0 + j delta held over period j; q[k] = sum_j (1 - a) a^(k-1-j) r[j+1] + a^k q0
        expected = Q0 + delta * (k - a * (1 - a**k) / (1 - a))
        np.testing.assert_allclose(q[k], expected, rtol=0, atol=1e-12)


def test_the_servo_telemetry_ends_with_the_lag_setpoint_for_the_next_period():
    """[q, applied, flags] then the lag's setpoint r[k+1] = q0 + (k + 1) delta, which the update stores."""
    delta, n = np.array([0.001, -0.002, 0.0005, 0.003, -0.001, 0.002]), len(Q0)
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource(delta))
    plant = builder.AddSystem(JointIncrementServo(Q0, servo=ServoSpec("first_order", time_constant_s=0.05)))
    builder.Connect(source.get_output_port(), plant.GetInputPort("joint_increments"))
    log = LogVectorOutput(plant.GetOutputPort("telemetry"), builder, T)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(10.5 * T)
    telemetry = log.FindLog(simulator.get_context()).data().T
    assert telemetry.shape == (11, 5 * n)
    for k, row in enumerate(telemetry):
        np.testing.assert_allclose(row[4 * n :], Q0 + (k + 1) * delta, rtol=0, atol=1e-15)
    np.testing.assert_allclose(telemetry[1:, :n], telemetry[:-1, :n] + telemetry[:-1, n : 2 * n], rtol=0, atol=0)


def test_the_first_order_servo_keeps_the_speed_limits():
    q = _servo_alone(ServoSpec("first_order", time_constant_s=0.001), np.full(6, 0.5), 20)
    steps = np.abs(np.diff(q["joint_positions"], axis=0))
    assert np.all(steps <= IRB2000.speed_limits * T * (1 + 1e-12))
    assert q["speed_saturated"][:-1].all()


@pytest.mark.parametrize("delay", [1, 3])
def test_the_delayed_servo_applies_each_command_delay_periods_late(delay):
    case = BUILTIN_CASES["traj1-dls-fb"].replace(servo=ServoSpec("delay", delay_periods=delay))
    logs = run_case(case).logs
    applied, commanded = logs["qdot"], logs["qdot_command"]
    np.testing.assert_array_equal(applied[:delay], 0.0)
    np.testing.assert_allclose(applied[delay:], commanded[:-delay], rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "servo", [ServoSpec("first_order", time_constant_s=0.03), ServoSpec("delay", delay_periods=2)], ids=str
)
def test_the_batch_engine_is_the_diagram_bitwise_with_every_servo(servo):
    cases = [BUILTIN_CASES[n].replace(servo=servo) for n in ("traj1-wdls-fb", "traj1-dls")]
    batch = simulate_batch(cases)
    for i, case in enumerate(cases):
        logs = run_case(case).logs
        for name, data in logs.items():
            np.testing.assert_array_equal(batch.run_logs(i)[name], data, err_msg=name)


def test_case_files_read_and_write_the_servo_table():
    data = BUILTIN_CASES["traj2-a"].to_dict()
    assert "servo" not in data  # the ideal servo is the default
    data["servo"] = {"model": "first_order", "time_constant_s": 0.02}
    case = case_from_dict(data)
    assert case.servo == ServoSpec("first_order", time_constant_s=0.02)
    assert case_from_dict(case.to_dict()) == case


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ('model = "spring"', "error: servo.model: must be one of ideal, first_order, delay, got 'spring'"),
        ('model = "first_order"', 'error: servo.time_constant_s: missing: model = "first_order" needs it'),
        ('model = "first_order"\ntime_constant_s = 0', "error: servo.time_constant_s: must be > 0 s"),
        ('model = "delay"\ndelay_periods = 0', "error: servo.delay_periods: "),
        ('model = "delay"\ndelay_periods = 1.5', "error: servo.delay_periods: must be a whole number"),
        ('model = "ideal"\ndelay_periods = 2', 'error: servo.delay_periods: only for model = "delay"'),
        ('model = "delay"\ndelay_periods = 1\ngain = 2', "error: servo.gain: unknown field; allowed: model"),
    ],
)
def test_bad_servo_tables_are_one_line_and_exit_2(tmp_path, capsys, table, message):
    text = (
        'name = "s"\nq0 = [0.0, 0.2618, -1.5708, 0.0, 0.15, 0.0]\ndp = [0.1, 0.0, 0.0]\nduration = 1.0\n'
        f'blend = 0.2\n[ik]\nscheme = "dls"\n[servo]\n{table}\n'
    )
    assert_case_file_refused(tmp_path, capsys, text, message)
