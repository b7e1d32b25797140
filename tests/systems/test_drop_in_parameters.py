"""The drop-in's parameters have every method of Drake's ``DifferentialInverseKinematicsParameters``, with Drake's
meaning: mapped to the law, or stored and reported once; vectors of the sizes Drake's take, and no other."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from pydrake.multibody.inverse_kinematics import DifferentialInverseKinematicsParameters
from pydrake.solvers import IpoptSolver, SolverOptions

from irb_drake.errors import InputError
from irb_drake.systems import DampedLeastSquaresIntegrator
from irb_drake.systems.damped_least_squares_parameters import STORED_ONLY, DampedLeastSquaresParameters

from ..arms import PANDA, UR5, T, plant_of

DRAKES_METHODS = sorted(name for name in dir(DifferentialInverseKinematicsParameters) if not name.startswith("_"))


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    if isinstance(a, SolverOptions):
        return a.options == b.options
    if isinstance(a, tuple):
        return all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    return np.array_equal(np.asarray(a), np.asarray(b))


def test_every_method_of_drakes_parameters_is_there_with_drakes_default_for_what_the_law_does_not_use():
    """Each public method of Drake's class exists on the integrator's parameters; the sizes are the plant's, and
    each setting of :data:`STORED_ONLY` reads Drake's default.  Fails before the fix: ``get_num_positions`` and
    ``set_end_effector_velocity_flag``, among others, raised AttributeError."""
    plant = plant_of(UR5)
    ours = DampedLeastSquaresIntegrator(plant, plant.GetFrameByName("tool0"), T).get_mutable_parameters()
    drakes = DifferentialInverseKinematicsParameters(plant.num_positions(), plant.num_velocities())
    assert len(DRAKES_METHODS) == 23
    missing = [name for name in DRAKES_METHODS if not callable(getattr(ours, name, None))]
    assert not missing
    assert (ours.get_num_positions(), ours.get_num_velocities()) == (drakes.get_num_positions(), 6)
    getters = {field: f"get_mutable_{field}" if field == "solver_options" else f"get_{field}" for field in STORED_ONLY}
    for field, getter in getters.items():
        assert getter in DRAKES_METHODS
        assert _same(getattr(ours, getter)(), getattr(drakes, getter)()), field


def test_a_setting_the_law_does_not_use_is_stored_and_said_once(caplog):
    """Each setter of :data:`STORED_ONLY` stores Drake's value, read back by its getter, and one warning names the
    setting the first time it is set to anything but Drake's default; the law's increments do not change."""
    plant = plant_of(UR5)
    ik = DampedLeastSquaresIntegrator(plant, plant.GetFrameByName("tool0"), T)
    params = ik.get_mutable_parameters()
    values = {
        "end_effector_velocity_flag": np.array([True, True, False, True, True, True]),
        "joint_acceleration_limits": (-np.ones(6), np.ones(6)),
        "end_effector_angular_speed_limit": 0.5,
        "maximum_scaling_to_report_stuck": 0.2,
    }
    with caplog.at_level(logging.WARNING, logger="irb_drake"):
        for field, value in values.items():
            for _ in range(2):
                getattr(params, f"set_{field}")(value)
            assert _same(getattr(params, f"get_{field}")(), value)
        params.set_end_effector_translational_velocity_limits(-np.ones(3), np.ones(3))
        params.get_mutable_solver_options().SetOption(IpoptSolver.id(), "tol", 1e-3)
        assert params.get_mutable_solver_options().options == {"Ipopt": {"tol": 1e-3}}
    lines = [r.getMessage() for r in caplog.records if "stored, not used" in r.getMessage()]
    assert len(lines) == len(STORED_ONLY)
    assert {line.split(": ")[1].split(" is stored")[0] for line in lines} == set(STORED_ONLY)


def test_drakes_object_with_settings_the_law_does_not_use_is_mapped_in_one_line(caplog):
    plant = plant_of(UR5)
    drake = DifferentialInverseKinematicsParameters(6, 6)
    drake.set_end_effector_velocity_flag(np.array([True] * 5 + [False]))
    drake.set_maximum_scaling_to_report_stuck(0.3)
    with caplog.at_level(logging.WARNING, logger="irb_drake"):
        ik = DampedLeastSquaresIntegrator(plant, plant.GetFrameByName("tool0"), T, drake)
        ik.get_mutable_parameters().set_maximum_scaling_to_report_stuck(0.4)  # said already, in the line
    lines = [r.getMessage() for r in caplog.records if "not used" in r.getMessage()]
    assert len(lines) == 1 and "end_effector_velocity_flag" in lines[0] and "maximum_scaling" in lines[0]
    np.testing.assert_array_equal(ik.get_parameters().get_end_effector_velocity_flag(), [True] * 5 + [False])


def test_the_panda_controls_its_arm_and_each_size_error_names_the_sizes_it_takes():
    """The Panda's default joints are those that move its hand: the columns of MultibodyPlant's Jacobian of
    ``panda_hand`` that are not zero (not its fingers).  A vector is taken over those 7 joints or the plant's 9
    positions, and an error says so; the UR5 refuses a 3-value posture.  Fails before the fix: the Panda's
    default held its fingers too (9 joints), and a 3-value posture on the UR5 was taken silently."""
    from pydrake.multibody.tree import JacobianWrtVariable

    panda = plant_of(PANDA, "panda_link0")
    hand = panda.GetFrameByName("panda_hand")
    context = panda.CreateDefaultContext()
    panda.SetPositions(context, np.random.default_rng(1).uniform(-1, 1, panda.num_positions()))
    J = panda.CalcJacobianSpatialVelocity(
        context, JacobianWrtVariable.kQDot, hand, np.zeros(3), panda.world_frame(), panda.world_frame()
    )
    moving = [j for j in range(panda.num_positions()) if np.abs(J[:, j]).max() > 0]
    ik = DampedLeastSquaresIntegrator(panda, hand, T)
    assert ik.model.num_joints == len(moving) == 7
    params = ik.get_mutable_parameters()
    params.set_nominal_joint_position(np.zeros(7))
    params.set_nominal_joint_position(np.zeros(9))
    with pytest.raises(InputError) as error:
        params.set_nominal_joint_position(np.zeros(8))
    assert str(error.value) == (
        "parameters.nominal_joint_position: needs 7 values (one per controlled joint) or 9 (one per position of "
        "the plant), got 8"
    )
    ur5 = plant_of(UR5)
    with pytest.raises(ValueError, match=r"nominal_joint_position: needs 6 values \(one per joint\), got 3"):
        DampedLeastSquaresIntegrator(
            ur5, ur5.GetFrameByName("tool0"), T, DampedLeastSquaresParameters(nominal_joint_position=np.zeros(3))
        )
