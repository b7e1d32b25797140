"""The drop-in reaches its target: feedback off the singular direction, joint limits in the solve, the posture
task, the status, and Drake's constructor forms and parameters."""

from __future__ import annotations

import inspect
import logging
import re

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsIntegrator,
    DifferentialInverseKinematicsParameters,
)
from pydrake.trajectories import PiecewisePose

from irb_drake.control.feedback import orientation_errors
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.io.parameters import IKParameters
from irb_drake.loop.tracking_status import IKStatus
from irb_drake.model.urdf import URDF_PATH
from irb_drake.studies.side_by_side import simulate_side_by_side
from irb_drake.systems import DampedLeastSquaresIntegrator
from irb_drake.systems.damped_least_squares_parameters import DampedLeastSquaresParameters

from ..arms import (
    PANDA,
    PANDA_JOINTS,
    PANDA_START,
    UR5,
    UR5_NEAR_WRIST,
    UR5_OUT_OF_REACH_START,
    T,
    drake_parameters,
    plant_of,
    pose,
)


def run_side_by_side(plant, frame, controllers: dict, q0_all, move_m, duration_s: float) -> dict:
    """Each controller follows a 1 s line of ``move_m`` with the orientation held, then holds the end; the final
    pose error from MultibodyPlant's kinematics and the peak joint speed (fraction of the limit) of each."""
    X0 = pose(plant, frame, q0_all)
    X1 = RigidTransform(X0.rotation(), X0.translation() + np.asarray(move_m))
    t = np.arange(round(duration_s / T) + 1) * T
    u = np.clip(t, 0.0, 1.0)  # a 1 s line, s = 3 u^2 - 2 u^3, then the target at rest
    line = X0.translation() + (3.0 * u**2 - 2.0 * u**3)[:, None] * np.asarray(move_m)
    trajectory = PiecewisePose.MakeLinear(list(t), [RigidTransform(X0.rotation(), p) for p in line])
    _, q, context = simulate_side_by_side(trajectory, controllers, q0_all, t[-1])
    ours = next(s for s in controllers.values() if isinstance(s, DampedLeastSquaresIntegrator))
    limits = ours.model.with_controlled(np.full(plant.num_positions(), np.inf), ours.model.speed_limits_rad_s)
    peak = {name: float(np.max(np.abs(np.diff(x, axis=0)) / T / limits)) for name, x in q.items()}
    previous = {name: x[-1] for name, x in q.items()}
    out = {}
    for name, system in controllers.items():
        X = pose(plant, frame, previous[name])
        out[name] = {
            "translation_m": float(np.linalg.norm(X.translation() - X1.translation())),
            "orientation_rad": float(np.linalg.norm(orientation_errors(X.rotation().matrix(), X1.rotation().matrix()))),
            "peak_speed": peak[name],
            "status": system.status(system.GetMyContextFromRoot(context)) if name != "drake" else None,
            "q": previous[name],
        }
    return out


def test_feedback_off_the_singular_direction_reaches_a_target_the_papers_law_stops_short_of():
    """A UR5 0.02 rad from its wrist singularity moves 15 cm with its orientation held.  The paper's law (rho = 0
    inside the singular region, all of the feedback) stops about 0.1 m short; ours shapes only the feedback along u6
    and reaches the target, as Drake's QP does, within the speed limits.  Fails before the fix: the drop-in's
    default was the paper's law."""
    plant = plant_of(UR5)
    frame = "tool0"
    E = plant.GetFrameByName(frame)
    controllers = {
        "paper": DampedLeastSquaresIntegrator(plant, E, T, IKParameters(feedback_gain=12.0)),
        "ours": DampedLeastSquaresIntegrator(plant, E, T),
    }
    model = controllers["ours"].model
    controllers["drake"] = DifferentialInverseKinematicsIntegrator(
        plant, E, T, drake_parameters(plant, model, model.lower_limits_rad, model.upper_limits_rad)
    )
    result = run_side_by_side(plant, frame, controllers, UR5_NEAR_WRIST, [0.0, 0.15, 0.0], 4.0)
    assert result["drake"]["translation_m"] < 1e-4
    assert result["ours"]["translation_m"] <= 1e-3 and result["ours"]["orientation_rad"] <= 1e-2
    assert result["ours"]["peak_speed"] <= 1.0 + 1e-12
    assert result["ours"]["peak_speed"] <= result["drake"]["peak_speed"]
    assert result["paper"]["translation_m"] > 0.05
    assert result["paper"]["status"] != IKStatus.TRACKING
    assert result["ours"]["status"] != IKStatus.STALLED


def test_through_the_papers_wrist_crossing_the_drop_in_lags_no_more_than_drakes_qp():
    """The IRb 2000 (MultibodyPlant of ``models/irb2000.urdf``) follows the paper's Trajectory 1 through its wrist
    singularity: the drop-in's defaults lag behind the line by no more than Drake's QP with the same limits, within
    the speed limits, and end on the target.  The line is the paper's (eq. of the blended segment written here).
    Fails before the fix: the feedback along u6 was bounded at 0.5 rad/s of joint speed, not at the speed limits,
    and the drop-in lagged 99 mm behind against Drake's 59 mm."""
    plant = plant_of(URDF_PATH, "base_link")
    E = plant.GetFrameByName("tool0")
    case = BUILTIN_CASES["traj1-dls"]
    q0 = np.array(case.q0)
    X0 = pose(plant, "tool0", q0)
    duration_s = case.duration + 0.5
    t = np.arange(round(duration_s / T) + 1) * T
    a = 1.0 / (case.blend * (case.duration - case.blend))  # the path parameter's acceleration in the blends

    def s_of(x: float) -> float:
        x = min(max(x, 0.0), case.duration)
        if x < case.blend:
            return 0.5 * a * x**2
        if x > case.duration - case.blend:
            return 1.0 - 0.5 * a * (case.duration - x) ** 2
        return 0.5 * a * case.blend**2 + a * case.blend * (x - case.blend)

    line = [RigidTransform(X0.rotation(), X0.translation() + s_of(x) * np.array(case.dp)) for x in t]
    trajectory = PiecewisePose.MakeLinear(list(t), line)
    ours = DampedLeastSquaresIntegrator(plant, E, T)
    model = ours.model
    controllers = {
        "ours": ours,
        "drake": DifferentialInverseKinematicsIntegrator(
            plant, E, T, drake_parameters(plant, model, model.lower_limits_rad, model.upper_limits_rad)
        ),
    }
    _, q, _ = simulate_side_by_side(trajectory, controllers, q0, t[-1])
    lag = {
        name: max(
            float(np.linalg.norm(pose(plant, "tool0", x).translation() - X.translation()))
            for x, X in zip(qs, line, strict=True)
        )
        for name, qs in q.items()
    }
    peak = {name: float(np.max(np.abs(np.diff(qs, axis=0)) / T / model.speed_limits_rad_s)) for name, qs in q.items()}
    previous = {name: qs[-1] for name, qs in q.items()}
    assert lag["ours"] <= lag["drake"]
    assert peak["ours"] <= 1.0 + 1e-12
    assert np.linalg.norm(pose(plant, "tool0", previous["ours"]).translation() - line[-1].translation()) <= 1e-3


def test_joint_limits_in_the_solve_end_no_farther_than_drakes_qp_where_clipping_ends_far():
    """A Panda whose elbow (joint 4) may open only 0.02 rad is asked to reach 0.1 m outward: out of reach.  With the
    limit inside the solve ours ends no farther than Drake's QP with the same limits; clipping after the solve
    ends farther, and no range is ever left."""
    plant = plant_of(PANDA, "panda_link0")
    frame = "panda_hand"
    E = plant.GetFrameByName(frame)
    probe = DampedLeastSquaresIntegrator(plant, E, T, joints=PANDA_JOINTS)
    lower, upper = probe.model.lower_limits_rad.copy(), probe.model.upper_limits_rad.copy()
    upper[3] = PANDA_START[3] + 0.02
    limits = {"joint_position_limits": (lower, upper)}
    clip = IKParameters(feedback_gain=12.0, shaped_feedback="singular_directions")
    controllers = {
        "clip": DampedLeastSquaresIntegrator(
            plant, E, T, DampedLeastSquaresParameters(clip, **limits), joints=PANDA_JOINTS
        ),
        "ours": DampedLeastSquaresIntegrator(plant, E, T, DampedLeastSquaresParameters(**limits), joints=PANDA_JOINTS),
        "drake": DifferentialInverseKinematicsIntegrator(
            plant, E, T, drake_parameters(plant, probe.model, lower, upper)
        ),
    }
    q0_all = probe.model.with_controlled(probe.model.default_positions, PANDA_START)
    result = run_side_by_side(plant, frame, controllers, q0_all, [0.1, 0.0, 0.0], 3.0)
    assert result["ours"]["translation_m"] <= result["drake"]["translation_m"]
    assert result["clip"]["translation_m"] > result["ours"]["translation_m"] + 0.02
    q = probe.model.controlled_positions(result["ours"]["q"])
    assert np.all(q >= lower - 1e-12) and np.all(q <= upper + 1e-12)
    assert result["ours"]["status"] in (IKStatus.AT_JOINT_LIMIT, IKStatus.STALLED)


def test_speed_limits_scale_the_whole_increment_and_keep_its_direction():
    """One cycle of ours asked for a fast move: the increment is parallel to the solved joint velocity (a full SVD's
    damped solution of the same system) and its fastest joint is at its limit."""
    plant = plant_of(UR5)
    E = plant.GetFrameByName("tool0")
    ik = DampedLeastSquaresIntegrator(plant, E, T)
    q = np.array([0.3, -1.2, 1.6, -1.9, -1.2, 0.0])
    X = pose(plant, "tool0", q)
    context = ik.CreateDefaultContext()
    ik.SetPositions(context, q)
    ik.GetInputPort("X_AE_desired").FixValue(
        context, RigidTransform(X.rotation(), X.translation() + np.array([0.3, 0, 0]))
    )
    state = ik.EvalUniquePeriodicDiscreteUpdate(context)
    dq = state.get_vector(0).get_value() - q
    _, _, J = ik.model.pose_and_jacobian(q)
    e = np.r_[0.3, 0.0, 0.0, 0.0, 0.0, 0.0]
    qdot = np.linalg.solve(J.T @ J, J.T @ (12.0 * e))  # outside the singular region: no damping
    ratio = np.abs(dq) / T / ik.model.speed_limits_rad_s
    assert ratio.max() == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(dq / np.linalg.norm(dq), qdot / np.linalg.norm(qdot), atol=1e-9)


def test_a_posture_task_moves_a_redundant_arm_in_its_null_space_only():
    """A Panda holding its pose with a centering gain toward a nominal posture: the hand stays (MultibodyPlant),
    and the null-space part of the distance to the nominal posture (a full SVD of J) shrinks; without the gain the
    joints do not move."""
    plant = plant_of(PANDA, "panda_link0")
    E = plant.GetFrameByName("panda_hand")
    nominal = PANDA_START + np.array([0.3, 0.0, -0.3, 0.0, 0.3, 0.0, 0.0])
    with_posture = DampedLeastSquaresIntegrator(
        plant,
        E,
        T,
        DampedLeastSquaresParameters(nominal_joint_position=nominal, joint_centering_gain=2.0),
        joints=PANDA_JOINTS,
    )
    without = DampedLeastSquaresIntegrator(plant, E, T, joints=PANDA_JOINTS)
    model = without.model
    q0_all = model.with_controlled(model.default_positions, PANDA_START)
    result = run_side_by_side(plant, "panda_hand", {"posture": with_posture, "none": without}, q0_all, [0, 0, 0], 2.0)
    assert result["posture"]["translation_m"] < 1e-3 and result["posture"]["orientation_rad"] < 1e-2
    np.testing.assert_allclose(result["none"]["q"], q0_all, atol=1e-9)

    def null_space_distance(q_all):
        q = model.controlled_positions(q_all)
        _, _, J = model.pose_and_jacobian(q)
        null = np.linalg.svd(J)[2][6:]  # the rows spanning J's null space
        return float(np.linalg.norm(null @ (nominal - q)))

    assert null_space_distance(result["posture"]["q"]) < 0.5 * null_space_distance(q0_all)


def test_a_stall_is_logged_once_and_every_step_when_asked(caplog):
    """The drop-in asked for a target 1 m away (out of reach) stalls once the target is at rest: one line, or one
    every stalled step when asked."""
    plant = plant_of(UR5)
    E = plant.GetFrameByName("tool0")
    once = DampedLeastSquaresIntegrator(plant, E, T)
    every = DampedLeastSquaresIntegrator(plant, E, T, log_only_when_result_state_changes=False)
    with caplog.at_level(logging.INFO, logger="irb_drake"):
        result = run_side_by_side(
            plant, "tool0", {"once": once, "every": every}, UR5_OUT_OF_REACH_START, [1.0, 0.0, 0.0], 4.0
        )
    once_lines = [r for r in caplog.records if once.get_name() in r.getMessage() and "stalled" in r.getMessage()]
    every_lines = [r for r in caplog.records if every.get_name() in r.getMessage() and "stalled" in r.getMessage()]
    assert len(once_lines) == 1 and "pose error" in once_lines[0].getMessage()
    assert float(re.search(r"t = ([0-9.]+) s", once_lines[0].getMessage())[1]) >= 1.0 + 0.5  # the target rests at 1 s
    assert len(every_lines) > 10
    assert result["once"]["status"] == IKStatus.STALLED
    assert once.GetOutputPort("status").size() == 1


def test_lagging_behind_a_moving_target_is_not_a_stall(caplog):
    """Near its wrist singularity the drop-in lags centimetres behind a moving target and then reaches it: no stall
    is logged.  Fails before the fix: the stall clock ran while the target moved, and a stall was logged at 0.6 s."""
    plant = plant_of(UR5)
    E = plant.GetFrameByName("tool0")
    ours = DampedLeastSquaresIntegrator(plant, E, T)
    with caplog.at_level(logging.INFO, logger="irb_drake"):
        result = run_side_by_side(plant, "tool0", {"ours": ours}, UR5_NEAR_WRIST, [0.0, 0.15, 0.0], 2.5)
    assert result["ours"]["translation_m"] <= 1e-3
    assert not [r for r in caplog.records if "stalled" in r.getMessage()]


def _drake_forms() -> list[list[str]]:
    """The parameter names of each of Drake's constructor overloads, read from its own signature text."""
    doc = DifferentialInverseKinematicsIntegrator.__init__.__doc__
    forms = re.findall(r"^\d+\. __init__\(self: [^,]+, (.*)\) -> None$", doc, flags=re.MULTILINE)
    assert len(forms) == 2
    return [[part.split(":")[0].strip() for part in form.split(", ")] for form in forms]


@pytest.mark.parametrize("form", [0, 1])
@pytest.mark.parametrize("keywords", [0, 2, 4])
def test_every_constructor_form_of_drakes_is_accepted(form, keywords):
    """Each overload of Drake's signature, with its last ``keywords`` arguments by keyword, builds Drake's integrator
    and ours alike."""
    plant = plant_of(UR5)
    names = _drake_forms()[form]
    values = {
        "robot": plant,
        "frame_A": plant.world_frame(),
        "frame_E": plant.GetFrameByName("tool0"),
        "time_step": T,
        "parameters": DifferentialInverseKinematicsParameters(6, 6),
        "robot_context": plant.CreateDefaultContext(),
        "log_only_when_result_state_changes": False,
    }
    positional = [values[n] for n in names[: len(names) - keywords]]
    by_name = {n: values[n] for n in names[len(names) - keywords :]}
    DifferentialInverseKinematicsIntegrator(*positional, **by_name)
    ours = DampedLeastSquaresIntegrator(*positional, **by_name)
    assert ours.get_parameters().get_time_step() == T
    assert ("frame_A" in names) == (len(names) == 7)


def test_drakes_parameters_map_and_say_what_they_cannot(caplog):
    plant = plant_of(UR5)
    E = plant.GetFrameByName("tool0")
    drake = DifferentialInverseKinematicsParameters(6, 6)
    nominal = np.array([0.1, -1.0, 1.2, -1.5, -1.0, 0.2])
    drake.set_nominal_joint_position(nominal)
    drake.set_joint_centering_gain(np.diag(np.full(6, 0.5)))
    drake.set_joint_position_limits((-np.full(6, 2.0), np.full(6, 2.5)))
    drake.set_joint_velocity_limits((-np.full(6, 1.5), np.full(6, 1.0)))
    drake.set_joint_acceleration_limits((-np.ones(6), np.ones(6)))
    with caplog.at_level(logging.WARNING, logger="irb_drake"):
        ours = DampedLeastSquaresIntegrator(plant, E, 0.01, drake)
    notes = [r.getMessage() for r in caplog.records if "not mapped" in r.getMessage()]
    assert len(notes) == 1 and "joint_acceleration_limits" in notes[0]
    params = ours.get_parameters()
    assert params.get_time_step() == 0.01
    np.testing.assert_array_equal(params.get_nominal_joint_position(), nominal)
    np.testing.assert_array_equal(params.get_joint_centering_gain(), np.full(6, 0.5))
    limits = params.limits(ours.model)
    np.testing.assert_array_equal(limits.speed_rad_s, np.full(6, 1.0))
    np.testing.assert_array_equal(limits.upper_rad, np.full(6, 2.5))
    assert ours.get_mutable_parameters() is params


def test_the_mutable_parameters_change_the_next_step():
    plant = plant_of(UR5)
    E = plant.GetFrameByName("tool0")
    ik = DampedLeastSquaresIntegrator(plant, E, T)
    q = np.array([0.0, -1.2, 1.6, -1.9, -1.2, 0.0])
    X = pose(plant, "tool0", q)

    def step() -> np.ndarray:  # in a fresh context: Drake caches a context's update, not the system's parameters
        context = ik.CreateDefaultContext()
        ik.SetPositions(context, q)
        target = RigidTransform(X.rotation(), X.translation() + np.array([0.01, 0, 0]))
        ik.GetInputPort("X_AE_desired").FixValue(context, target)
        return ik.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).get_value().copy()

    before = step()
    ik.get_mutable_parameters().replace_ik(feedback_gain=24.0)
    after = step()
    np.testing.assert_allclose(after - q, 2.0 * (before - q), rtol=1e-6)


def test_forward_kinematics_is_drakes():
    plant = plant_of(UR5)
    E = plant.GetFrameByName("tool0")
    A = plant.GetFrameByName("base_link")
    ours = DampedLeastSquaresIntegrator(plant, A, E, T)
    drake = DifferentialInverseKinematicsIntegrator(plant, A, E, T, DifferentialInverseKinematicsParameters(6, 6))
    q = np.array([0.2, -1.1, 1.5, -1.8, -1.2, 0.3])
    c_ours, c_drake = ours.CreateDefaultContext(), drake.CreateDefaultContext()
    ours.SetPositions(c_ours, q)
    drake.SetPositions(c_drake, q)
    np.testing.assert_allclose(
        ours.ForwardKinematics(c_ours).GetAsMatrix4(), drake.ForwardKinematics(c_drake).GetAsMatrix4(), atol=1e-12
    )


def test_preconditions_raise_with_what_is_wrong():
    plant = plant_of(UR5)
    E = plant.GetFrameByName("tool0")
    with pytest.raises(ValueError, match="frame_E must differ from frame_A"):
        DampedLeastSquaresIntegrator(plant, E, E, T)
    with pytest.raises(ValueError, match="time_step"):
        DampedLeastSquaresIntegrator(plant, E, -1.0)
    with pytest.raises(TypeError, match="expected"):
        DampedLeastSquaresIntegrator(plant, E)
    with pytest.raises(TypeError, match="parameters"):
        DampedLeastSquaresIntegrator(plant, E, T, "fast")
    with pytest.raises(ValueError, match="for 7 positions, the plant has 6"):
        DampedLeastSquaresIntegrator(plant, E, T, DifferentialInverseKinematicsParameters(7, 7))


def test_x_we_desired_warns_once_as_drakes_does(caplog):
    plant = plant_of(UR5)
    ik = DampedLeastSquaresIntegrator(plant, plant.GetFrameByName("tool0"), T)
    with caplog.at_level(logging.WARNING, logger="irb_drake"):
        ik.GetInputPort("X_AE_desired")
        ik.GetInputPort("X_WE_desired")
        ik.get_input_port(1)
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 1 and "`X_AE_desired`" in lines[0] and "deprecated" in lines[0]


def test_the_defaults_are_the_ones_the_docstring_gives():
    doc = inspect.getdoc(DampedLeastSquaresParameters)
    params = DampedLeastSquaresParameters()
    ik = params.get_ik()
    for field in ("epsilon", "lambda_max", "feedback_gain"):
        assert f"{field}={getattr(ik, field)!r}" in doc
    for field in ("scheme", "estimator", "shaped_feedback", "limit_handling"):
        assert f'{field}="{getattr(ik, field)}"' in doc
    assert f"{params.get_time_step()} s" in doc
