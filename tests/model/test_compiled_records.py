"""The typed records: the joint limits and the arm as the compiled code reads them, and the records of vectors
(the estimate and the cycle's result) whose fields are named once, in irb_drake.control.layout."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from irb_drake.control import layout
from irb_drake.control.cycle import IKCycle
from irb_drake.io.parameters import IKParameters
from irb_drake.loop.ik_step import DampedLeastSquares, VelocityLaw, telemetry_size
from irb_drake.model.arm import compiled_arm
from irb_drake.model.joint_limits import JointLimits, joint_limits
from irb_drake.model.kinematics import IRB2000_KINEMATICS, kinematics
from irb_drake.model.robot import IRB2000
from irb_drake.systems import IKController


@pytest.mark.parametrize("fields", [layout.ESTIMATE_FIELDS, layout.RESULT_FIELDS], ids=["estimate", "result"])
@pytest.mark.parametrize("n", [6, 7, 9])
def test_each_field_has_its_own_place_and_its_code_finds_it(fields, n):
    slices = layout.estimate_slices(n) if fields is layout.ESTIMATE_FIELDS else layout.result_slices(n)
    size = layout.estimate_size(n) if fields is layout.ESTIMATE_FIELDS else layout.result_size(n)
    covered = np.zeros(size, int)
    for part in slices.values():
        covered[part] += 1
    assert (covered == 1).all()  # the fields partition the vector
    fixed = sum(s for _, s, _, _ in fields if isinstance(s, int))
    letters = {"n": n, "m": layout.solve_size(n)}
    for name, s, _, _ in fields:
        code = getattr(layout, name.upper())
        length = s if isinstance(s, int) else letters[s]
        assert layout.field_start(code, fixed, length) == slices[name].start
        assert slices[name].stop - slices[name].start == length


def test_a_cycle_reads_its_fields_by_their_kind():
    q = np.array([0.1, 0.4, -0.3, 0.2, 0.5, 0.1])
    k = kinematics(q)
    scheme = DampedLeastSquares(IKParameters().cycle_settings(), IRB2000_KINEMATICS)
    telemetry = np.empty(telemetry_size(scheme))
    scheme.step(q, k.p_m, k.R, np.array([0.1, 0, 0, 0, 0, 0]), scheme.start(q), telemetry)
    c = IKCycle(telemetry[: layout.result_size(6)], telemetry[layout.result_size(6) :], 6, 0.012)
    assert isinstance(c.estimate_crossing, bool) and isinstance(c.fault, int) and isinstance(c.damping, float)
    assert c.command_limited.dtype == bool and c.joint_increments.shape == (6,)
    np.testing.assert_array_equal(c.joint_velocity_command, c.joint_increments / 0.012)
    with pytest.raises(AttributeError, match="no field 'lambda'"):
        getattr(c, "lambda")


def test_joint_limits_are_one_read_only_record():
    limits = joint_limits(IRB2000_KINEMATICS)
    np.testing.assert_array_equal(limits.speed_rad_s, IRB2000.speed_limits)
    assert limits.num_joints == 6
    with pytest.raises(ValueError, match="different lengths"):
        JointLimits([0, 0], [1, 1, 1], [1, 1])
    with pytest.raises(ValueError):
        np.asarray(limits.lower_rad)[0] = 1.0  # a model's limits cannot change under a controller
    again = pickle.loads(pickle.dumps(limits))
    np.testing.assert_array_equal(again.upper_rad, limits.upper_rad)


def test_an_arm_survives_pickling_and_computes_the_same_kinematics():
    from irb_drake.loop.closed_loop import arm_jacobians

    arm = compiled_arm(IRB2000_KINEMATICS)
    again = pickle.loads(pickle.dumps(arm))
    q = np.random.default_rng(3).uniform(-1, 1, (5, 6))
    np.testing.assert_array_equal(arm_jacobians(again, q), arm_jacobians(arm, q))
    np.testing.assert_allclose(arm_jacobians(arm, q)[2], kinematics(q[2]).J, atol=1e-14)


def test_a_controller_declares_the_ports_its_scheme_names():
    law = VelocityLaw("pinv", lambda q, v: np.linalg.solve(kinematics(q).J, v), IRB2000_KINEMATICS)
    dls = DampedLeastSquares(IKParameters().cycle_settings(), IRB2000_KINEMATICS)
    for scheme in (law, dls):
        system = IKController(scheme)
        names = [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]
        assert names == [*scheme.ports, "telemetry"]
        assert system.GetOutputPort("telemetry").size() == telemetry_size(scheme)
