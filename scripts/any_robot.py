"""The paper's controller on arms that are not the IRb 2000, beside Drake's differential-IK integrator.

A UR5 and a Franka Panda (the URDFs of PyPI ``example-robot-data``) move through a
configuration q_s where their smallest singular value vanishes: for the UR5 its wrist
singularity (wrist 2 at 0); for the Panda, whose wrist axes do not meet (joint 7 is offset),
one inside its workspace with the elbow bent: joint 2 at the least sigma6 of a scan (near 0)
with joint 3 at pi/2.  The desired motion runs from the pose of q_s with one joint offset one
way to the pose with it offset the other way, as a straight line and a constant-rate rotation,
so the exact solution passes close to q_s.  One Diagram holds one
PoseTrajectorySource (a Drake ``PiecewisePose``) driving, side by side:

* ``DampedLeastSquaresIntegrator`` (ours) with the DLS scheme;
* ours with the weighted scheme along the estimated singular direction;
* Drake's ``DifferentialInverseKinematicsIntegrator`` with the arm's speed and range limits.

It then runs the drop-in's defaults beside Drake's integrator from several starts (``SCENARIOS``: a
wrist-singularity end, a start near a range limit, a posture task, targets out of reach).  It also runs the
paper's Trajectory 1 on the IRb 2000 with ``ik.weighting = "wrist"`` and
``"singular_direction"``.  It writes ``docs/any_robot.md`` and ``docs/figures/any_robot.png``:

    pip install -e '.[test]'        # example-robot-data is a test and example dependency
    python scripts/any_robot.py --docs docs
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
from importlib.metadata import distribution
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsIntegrator,
    DifferentialInverseKinematicsParameters,
)
from pydrake.trajectories import PiecewisePose

from irb_drake.control.feedback import orientation_errors
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.io.outputs import check_docs_dir, text_writer, write_into
from irb_drake.io.parameters import IKParameters
from irb_drake.model.plant_kinematics import PlantKinematics
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.model.urdf import URDF_PATH
from irb_drake.motion.blended_line import desired_motion_at
from irb_drake.sim.simulation import run_case
from irb_drake.studies.results_page import table_cell
from irb_drake.studies.side_by_side import simulate_side_by_side
from irb_drake.systems import DampedLeastSquaresIntegrator
from irb_drake.systems.damped_least_squares_parameters import DROP_IN_IK, DampedLeastSquaresParameters
from irb_drake.viz.palette import COLOURS

ROBOTS = Path(str(distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data")))
PACKAGES = {"example-robot-data": ROBOTS}
DURATION_S = 1.5
#: The start's and the end's offsets from the singular configuration, in the singular joint [rad].
START_OFFSET_RAD = 0.3
FEEDBACK_GAIN = 12.0  # 1/s, the paper's K


@dataclasses.dataclass(frozen=True)
class ExampleArm:
    name: str
    urdf: Path
    base: str
    frame: str
    joints: tuple[str, ...] | None
    q_singular: tuple[float, ...]
    """A configuration on the singular set, or the start of the scan that finds one."""
    singular_joint: int
    """0-based joint that leaves the singular set; the start is offset in it."""
    scan: bool = False
    """Set ``singular_joint`` to the least sigma6 of a scan around ``q_singular``."""


ARMS = (
    ExampleArm(
        "UR5",
        ROBOTS / "robots/ur_description/urdf/ur5_robot.urdf",
        "base_link",
        "tool0",
        None,
        (0.0, -1.2, 1.6, -1.9, 0.0, 0.0),
        singular_joint=4,
    ),
    ExampleArm(
        "Panda",
        ROBOTS / "robots/panda_description/urdf/panda.urdf",
        "panda_link0",
        "panda_hand",
        tuple(f"panda_joint{i}" for i in range(1, 8)),
        (0.47, 0.0, np.pi / 2, -1.37, 0.03, 2.55, -1.76),
        singular_joint=1,
        scan=True,
    ),
)

SCHEMES = {
    "ours, DLS": IKParameters(feedback_gain=FEEDBACK_GAIN),
    "ours, WDLS along u6": IKParameters(scheme="wdls", weighting="singular_direction", feedback_gain=FEEDBACK_GAIN),
    "ours, the drop-in's defaults": DROP_IN_IK,
}
DRAKE = "Drake's integrator"


def smallest_singular_value(model: PlantKinematics, q: np.ndarray) -> float:
    return float(np.linalg.svd(model.pose_and_jacobian(q)[2], compute_uv=False)[-1])


def singular_configuration(arm: ExampleArm, model: PlantKinematics) -> np.ndarray:
    q = np.array(arm.q_singular)
    if arm.scan:
        j = arm.singular_joint
        values = np.linspace(
            max(model.lower_limits_rad[j], q[j] - 0.5), min(model.upper_limits_rad[j], q[j] + 0.5), 2001
        )
        sigmas = [smallest_singular_value(model, np.r_[q[:j], v, q[j + 1 :]]) for v in values]
        q[j] = values[int(np.argmin(sigmas))]
    return q


def tracking_errors(model: PlantKinematics, trajectory, t: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, ...]:
    """Translation [m] and orientation [rad] errors against ``trajectory`` at ``t``, and sigma6 of J, from
    MultibodyPlant's kinematics of the joint positions ``q``."""
    desired = [trajectory.GetPose(x) for x in t]
    p_d = np.array([X.translation() for X in desired])
    R_d = np.array([X.rotation().matrix() for X in desired])
    poses = [model.pose_and_jacobian(x) for x in q]
    translation = np.linalg.norm(np.array([x[0] for x in poses]) - p_d, axis=1)
    orientation = np.linalg.norm(orientation_errors(np.array([x[1] for x in poses]), R_d), axis=1)
    sigma = np.array([np.linalg.svd(x[2], compute_uv=False)[-1] for x in poses])
    return translation, orientation, sigma


def run_arm(arm: ExampleArm) -> dict:
    model = PlantKinematics(arm.urdf, arm.frame, arm.base, joints=arm.joints, packages=PACKAGES)
    plant = model.plant
    q_s = singular_configuration(arm, model)
    q0, q1 = q_s.copy(), q_s.copy()
    q0[arm.singular_joint] += START_OFFSET_RAD
    q1[arm.singular_joint] -= START_OFFSET_RAD
    q0_all = model.with_controlled(model.default_positions, q0)
    X_a, X_b = (model.frame_pose_in_world(q, plant.GetFrameByName(arm.frame)) for q in (q0, q1))
    zero = np.zeros((3, 1))
    trajectory = PiecewisePose.MakeCubicLinearWithEndLinearVelocity([0.0, DURATION_S], [X_a, X_b], zero, zero)

    frame_A, frame_E = plant.world_frame(), plant.GetFrameByName(arm.frame)
    controllers = {
        name: DampedLeastSquaresIntegrator(plant, frame_A, frame_E, CONTROL_PERIOD_S, params, joints=arm.joints)
        for name, params in SCHEMES.items()
    }
    parameters = DifferentialInverseKinematicsParameters(plant.num_positions(), plant.num_velocities())
    all_lower = model.with_controlled(model.default_positions, model.lower_limits_rad)
    all_upper = model.with_controlled(model.default_positions, model.upper_limits_rad)
    all_speed = model.with_controlled(np.zeros(plant.num_velocities()), model.speed_limits_rad_s)
    parameters.set_joint_position_limits((all_lower, all_upper))
    parameters.set_joint_velocity_limits((-all_speed, all_speed))
    controllers[DRAKE] = DifferentialInverseKinematicsIntegrator(plant, frame_A, frame_E, CONTROL_PERIOD_S, parameters)
    stuck = np.zeros(round(DURATION_S / CONTROL_PERIOD_S) + 1, dtype=bool)

    def record_stuck(k, context):
        status = controllers[DRAKE].GetMyContextFromRoot(context).get_discrete_state(1).get_value()[0]
        stuck[k] = status == 2  # DifferentialInverseKinematicsStatus.kStuck

    t, q_log, _ = simulate_side_by_side(
        trajectory, controllers, q0_all, DURATION_S, model.controlled_positions, record_stuck
    )
    rows = {}
    for name, q in q_log.items():
        translation, orientation, sigma = tracking_errors(model, trajectory, t, q)
        speed = np.abs(np.diff(q, axis=0)) / CONTROL_PERIOD_S / model.speed_limits_rad_s
        rows[name] = {
            "final_translation_mm": 1e3 * translation[-1],
            "largest_translation_mm": 1e3 * translation.max(),
            "final_orientation_mrad": 1e3 * orientation[-1],
            "peak_speed_fraction": speed.max(),
            "min_sigma6": sigma.min(),
            "translation_mm": 1e3 * translation,
            "sigma6": sigma,
        }
    return {
        "arm": arm,
        "model": model,
        "q_singular": q_s,
        "sigma6_singular": smallest_singular_value(model, q_s),
        "length_m": float(np.linalg.norm(X_b.translation() - X_a.translation())),
        "rotation_rad": float(abs((X_a.rotation().inverse() @ X_b.rotation()).ToAngleAxis().angle())),
        "q0": q0,
        "t": t,
        "rows": rows,
        "stuck": stuck,
    }


def stuck_intervals(t: np.ndarray, stuck: np.ndarray) -> str:
    """The sample times where Drake reports ``stuck``, as intervals."""
    if not stuck.any():
        return "never"
    edges = np.flatnonzero(np.diff(np.r_[0, stuck.astype(int), 0]))
    return ", ".join(f"{t[a]:.3f}-{t[b - 1]:.3f} s" for a, b in zip(edges[::2], edges[1::2], strict=True))


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A start and a target: a line of ``move_m`` in :data:`MOVE_S` with the orientation held, then the target held
    (:func:`held_line`)."""

    name: str
    arm: ExampleArm
    q0: tuple[float, ...]
    move_m: tuple[float, float, float]
    duration_s: float = 4.0
    limited_joint: int | None = None
    """0-based joint whose upper range is cut to 0.02 rad above its start, for both controllers."""
    posture_gain: float = 0.0
    """Centering gain [1/s] toward q0, for both controllers (Drake's ``joint_centering_gain``)."""


SCENARIOS = (
    Scenario(
        "UR5, 0.02 rad from its wrist singularity, 15 cm along y",
        ARMS[0],
        (0.0, -1.2, 1.6, -1.9, 0.02, 0.0),
        (0.0, 0.15, 0.0),
    ),
    Scenario(
        "UR5, 0.02 rad from its wrist singularity, 15 cm along x",
        ARMS[0],
        (0.0, -1.2, 1.6, -1.9, 0.02, 0.0),
        (0.15, 0.0, 0.0),
    ),
    Scenario("UR5, a target 1 m away: out of reach", ARMS[0], (0.0, -1.2, 1.6, -1.9, -1.2, 0.0), (1.0, 0.0, 0.0)),
    Scenario(
        "Panda, elbow 0.02 rad from its range limit, 10 cm outward: out of reach",
        ARMS[1],
        (0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785),
        (0.1, 0.0, 0.0),
        limited_joint=3,
    ),
    Scenario(
        "Panda, elbow 0.02 rad from its range limit, 3 cm outward",
        ARMS[1],
        (0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785),
        (0.03, 0.0, 0.0),
        limited_joint=3,
    ),
    Scenario(
        "Panda, posture task (gain 2 1/s toward the start), 10 cm along y",
        ARMS[1],
        (0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785),
        (0.0, 0.1, 0.0),
        posture_gain=2.0,
    ),
)
#: The scenarios' line takes this long [s]; the target is then at rest.
MOVE_S = 1.0


def through_samples(rotation, t: np.ndarray, positions: np.ndarray) -> PiecewisePose:
    """A ``PiecewisePose`` through ``positions`` (k, 3) [m] at the times ``t`` (k,) [s], at a fixed ``rotation``."""
    return PiecewisePose.MakeLinear(list(t), [RigidTransform(rotation, p) for p in positions])


def held_line(X0: RigidTransform, X1: RigidTransform, duration_s: float) -> PiecewisePose:
    """From ``X0`` to ``X1`` along a straight line in :data:`MOVE_S` (``s = 3 u^2 - 2 u^3``, at rest at both
    ends), the orientation held, then ``X1`` until ``duration_s``: a ``PiecewisePose`` through its samples at
    every control period."""
    t = np.arange(round(duration_s / CONTROL_PERIOD_S) + 1) * CONTROL_PERIOD_S
    u = np.clip(t / MOVE_S, 0.0, 1.0)
    s = 3.0 * u**2 - 2.0 * u**3
    p0, p1 = X0.translation(), X1.translation()
    return through_samples(X0.rotation(), t, p0 + s[:, None] * (p1 - p0))


#: Drake's DifferentialInverseKinematicsStatus, by its value.
DRAKE_STATUS = {0: "solution found", 1: "no solution", 2: "stuck"}


def run_scenario(scenario: Scenario) -> dict:
    """Ours (the drop-in's defaults) and Drake's integrator, with the same limits and posture task."""
    arm = scenario.arm
    model = PlantKinematics(arm.urdf, arm.frame, arm.base, joints=arm.joints, packages=PACKAGES)
    plant = model.plant
    E = plant.GetFrameByName(arm.frame)
    q0 = np.array(scenario.q0)
    lower, upper = model.lower_limits_rad.copy(), model.upper_limits_rad.copy()
    if scenario.limited_joint is not None:
        upper[scenario.limited_joint] = q0[scenario.limited_joint] + 0.02
    ours_params = DampedLeastSquaresParameters(
        joint_position_limits=(lower, upper), nominal_joint_position=q0, joint_centering_gain=scenario.posture_gain
    )
    drake_params = DifferentialInverseKinematicsParameters(plant.num_positions(), plant.num_velocities())
    speed = model.with_controlled(np.ones(plant.num_velocities()), model.speed_limits_rad_s)
    drake_params.set_joint_position_limits(
        (
            model.with_controlled(plant.GetPositionLowerLimits(), lower),
            model.with_controlled(plant.GetPositionUpperLimits(), upper),
        )
    )
    drake_params.set_joint_velocity_limits((-speed, speed))
    q0_all = model.with_controlled(model.default_positions, q0)
    drake_params.set_nominal_joint_position(q0_all)
    drake_params.set_joint_centering_gain(scenario.posture_gain * np.eye(plant.num_velocities()))
    controllers = {
        "ours": DampedLeastSquaresIntegrator(plant, E, CONTROL_PERIOD_S, ours_params, joints=arm.joints),
        DRAKE: DifferentialInverseKinematicsIntegrator(plant, E, CONTROL_PERIOD_S, drake_params),
    }
    X0 = model.frame_pose_in_world(q0, E)
    X1 = RigidTransform(X0.rotation(), X0.translation() + np.array(scenario.move_m))
    trajectory = held_line(X0, X1, scenario.duration_s)
    statuses: list[str] = []

    def record_status(k, context):
        ours = controllers["ours"]
        statuses.append(ours.status(ours.GetMyContextFromRoot(context)).name.lower().replace("_", " "))

    t, q, context = simulate_side_by_side(
        trajectory, controllers, q0_all, scenario.duration_s, model.controlled_positions, record_status
    )
    rows = {}
    for name, system in controllers.items():
        translation, orientation, _ = tracking_errors(model, trajectory, t, q[name])
        speed_fraction = np.abs(np.diff(q[name], axis=0)) / CONTROL_PERIOD_S / model.speed_limits_rad_s
        at_range = (q[name][1:] >= upper - 1e-9) | (q[name][1:] <= lower + 1e-9)
        at_limit = np.any((speed_fraction >= 1.0 - 1e-6) | at_range, axis=1)
        sub_context = system.GetMyContextFromRoot(context)
        if name == DRAKE:
            status = DRAKE_STATUS[int(sub_context.get_discrete_state(1).get_value()[0])]
        else:
            status = system.status(sub_context).name.lower().replace("_", " ")
        rows[name] = {
            "final_translation_mm": 1e3 * float(translation[-1]),
            "largest_translation_mm": 1e3 * float(translation.max()),
            "final_orientation_mrad": 1e3 * float(orientation[-1]),
            "peak_speed_fraction": float(speed_fraction.max()),
            "time_at_limit_s": float(at_limit.sum() * CONTROL_PERIOD_S),
            "status": status,
            "velocity_fraction": np.diff(q[name], axis=0) / CONTROL_PERIOD_S / model.speed_limits_rad_s,
        }
    return {"scenario": scenario, "rows": rows, "t": t, "statuses": statuses, "joint_names": model.joint_names}


#: After the status first says stalled, the arm is to hold still within this long [s] ...
SETTLE_S = 0.5
#: ... every joint below this fraction of its speed limit.
STILL_FRACTION = 0.01


def hold_measures(result: dict) -> dict[str, dict]:
    """For a scenario out of reach: when ours first reports a stall, and for each controller from then on plus
    :data:`SETTLE_S`, the largest joint speed (fraction of its limit) and the number of sign changes of a joint's
    velocity."""
    first = result["statuses"].index("stalled") if "stalled" in result["statuses"] else None
    out = {}
    for name, row in result["rows"].items():
        if first is None:
            out[name] = {"stalled_s": None, "largest_speed_fraction": None, "sign_changes": None}
            continue
        later = row["velocity_fraction"][first + round(SETTLE_S / CONTROL_PERIOD_S) :]
        out[name] = {
            "stalled_s": float(result["t"][first]),
            "largest_speed_fraction": float(np.abs(later).max()),
            "sign_changes": int((np.sign(later[1:]) * np.sign(later[:-1]) < 0).sum()),
        }
    return out


#: The paper's trajectories run on the IRb 2000 through MultibodyPlant (``models/irb2000.urdf``).
PAPER_TRAJECTORIES = ("traj1-dls", "traj1-wdls", "traj2-a")
#: After the paper's motion, the end pose is held for this long [s].
HOLD_S = 0.5


def paper_line(case, model: PlantKinematics) -> tuple[PiecewisePose, float]:
    """A case's desired line as a ``PiecewisePose`` through its samples at every period, then its end held for
    :data:`HOLD_S`; and that duration [s]."""
    X0 = model.frame_pose_in_world(np.array(case.q0), model.plant.GetFrameByName("tool0"))
    duration_s = case.duration + HOLD_S
    t = np.arange(round(duration_s / CONTROL_PERIOD_S) + 1) * CONTROL_PERIOD_S
    positions = np.empty((t.size, 3))
    for k, x in enumerate(t):
        desired_motion_at(x, X0.translation(), np.array(case.dp), case.duration, case.blend, positions[k], np.empty(6))
    return through_samples(X0.rotation(), t, positions), duration_s


def drake_limits(model: PlantKinematics, params):
    """Drake's parameters ``params`` with the model's range and speed limits (an arm of all the plant's joints)."""
    params.set_joint_position_limits((model.lower_limits_rad, model.upper_limits_rad))
    params.set_joint_velocity_limits((-model.speed_limits_rad_s, model.speed_limits_rad_s))
    return params


def run_paper_trajectory(case_name: str) -> dict:
    """The case's line (a ``PiecewisePose`` through its samples at every period) on the IRb 2000: ours with the
    case's law and K = 12, ours with the drop-in's defaults, and Drake's integrator with the same limits."""
    case = BUILTIN_CASES[case_name]
    model = PlantKinematics(URDF_PATH, "tool0", "base_link")
    plant = model.plant
    E = plant.GetFrameByName("tool0")
    q0 = np.array(case.q0)
    trajectory, duration_s = paper_line(case, model)
    drake_params = drake_limits(model, DifferentialInverseKinematicsParameters(6, 6))
    paper_law = dataclasses.replace(case.ik, feedback_gain=FEEDBACK_GAIN)
    controllers = {
        f"ours, the paper's law ({case.ik.scheme.upper()}, K = {FEEDBACK_GAIN:g})": DampedLeastSquaresIntegrator(
            plant, E, CONTROL_PERIOD_S, DampedLeastSquaresParameters(ik=paper_law)
        ),
        "ours, the drop-in's defaults": DampedLeastSquaresIntegrator(plant, E, CONTROL_PERIOD_S),
        DRAKE: DifferentialInverseKinematicsIntegrator(plant, E, CONTROL_PERIOD_S, drake_params),
    }
    t, q_log, _ = simulate_side_by_side(trajectory, controllers, q0, duration_s, model.controlled_positions)
    rows = {}
    for name, q in q_log.items():
        translation, orientation, _ = tracking_errors(model, trajectory, t, q)
        speed = np.abs(np.diff(q, axis=0)) / CONTROL_PERIOD_S / model.speed_limits_rad_s
        rows[name] = {
            "largest_translation_mm": 1e3 * float(translation.max()),
            "largest_orientation_mrad": 1e3 * float(orientation.max()),
            "final_translation_mm": 1e3 * float(translation[-1]),
            "final_orientation_mrad": 1e3 * float(orientation[-1]),
            "peak_speed_fraction": float(speed.max()),
        }
    return {"case": case, "rows": rows}


#: The sizes of the singular region the drop-in tries on Trajectory 1 (its ``epsilon``; the default is the paper's).
EPSILONS = (0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.04, 0.06)


def trajectory1_epsilons() -> dict:
    """The drop-in's defaults with each of :data:`EPSILONS` on Trajectory 1 (its line, as
    :func:`run_paper_trajectory` runs it), beside Drake's integrator: the largest errors of each."""
    case = BUILTIN_CASES["traj1-wdls"]
    model = PlantKinematics(URDF_PATH, "tool0", "base_link")
    plant = model.plant
    E = plant.GetFrameByName("tool0")
    trajectory, duration_s = paper_line(case, model)
    controllers = {
        epsilon: DampedLeastSquaresIntegrator(
            plant, E, CONTROL_PERIOD_S, DampedLeastSquaresParameters(dataclasses.replace(DROP_IN_IK, epsilon=epsilon))
        )
        for epsilon in EPSILONS
    }
    controllers[DRAKE] = DifferentialInverseKinematicsIntegrator(
        plant, E, CONTROL_PERIOD_S, drake_limits(model, DifferentialInverseKinematicsParameters(6, 6))
    )
    t, q_log, _ = simulate_side_by_side(
        trajectory, controllers, np.array(case.q0), duration_s, model.controlled_positions
    )
    rows = {}
    for name, q in q_log.items():
        translation, orientation, _ = tracking_errors(model, trajectory, t, q)
        rows[name] = {
            "largest_translation_mm": 1e3 * translation.max(),
            "largest_orientation_mrad": 1e3 * orientation.max(),
        }
    drake = rows.pop(DRAKE)
    meets = [
        e
        for e, row in rows.items()
        if row["largest_orientation_mrad"] <= 2.0 * drake["largest_orientation_mrad"]
        and row["largest_translation_mm"] < drake["largest_translation_mm"]
    ]
    return {"rows": rows, "drake": drake, "meets": meets}


def trajectory1_weightings() -> list[tuple[str, dict]]:
    rows = []
    for name in ("traj1-wdls", "traj1-wdls-fb"):
        case = BUILTIN_CASES[name]
        for weighting in ("wrist", "singular_direction"):
            variant = dataclasses.replace(case, ik=dataclasses.replace(case.ik, weighting=weighting))
            summary = run_case(variant).summary
            rows.append((f"{name}, {weighting}", dataclasses.asdict(summary)))
    return rows


def figure(results: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(results), figsize=(5.5 * len(results), 6), sharex=True, squeeze=False)
    for column, result in enumerate(results):
        for name, row in result["rows"].items():
            axes[0, column].plot(result["t"], row["translation_mm"], label=name)
            axes[1, column].plot(result["t"], row["sigma6"], label=name)
        axes[0, column].set_title(result["arm"].name)
        axes[0, column].set_ylabel("translation error [mm]")
        axes[1, column].set_ylabel("sigma6 of J")
        axes[1, column].set_xlabel("t [s]")
        axes[0, column].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def out_of_reach(side_by_side: list[dict]) -> list[dict]:
    return [result for result in side_by_side if "out of reach" in result["scenario"].name]


def hold_figure(side_by_side: list[dict], path: Path) -> None:
    """Each joint's velocity (fraction of its speed limit) over time, ours above Drake's, for each scenario out
    of reach; the dotted line is where ours first reports a stall."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    results = out_of_reach(side_by_side)
    fig, axes = plt.subplots(2, len(results), figsize=(6.5 * len(results), 5.5), sharex=True, squeeze=False)
    for column, result in enumerate(results):
        stalled = hold_measures(result)["ours"]["stalled_s"]
        for row, name in enumerate(("ours", DRAKE)):
            ax = axes[row, column]
            for j, joint in enumerate(result["joint_names"]):
                ax.plot(
                    result["t"][1:],
                    result["rows"][name]["velocity_fraction"][:, j],
                    color=COLOURS[j],
                    lw=1,
                    label=joint,
                )
            if stalled is not None:
                ax.axvline(stalled, color="0.3", ls=":", lw=1)
            ax.set_ylim(-1.05, 1.05)
            ax.set_title(f"{result['scenario'].name.split(':')[0]}: {name}", fontsize=9)
            ax.set_ylabel("joint velocity / limit")
        axes[1, column].set_xlabel("t [s]")
        axes[0, column].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def epsilon_figure(sweep: dict, path: Path) -> None:
    """The drop-in's largest errors on Trajectory 1 against the size of its singular region, Drake's dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    epsilons = list(sweep["rows"])
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for ax, key, label in (
        (axes[0], "largest_translation_mm", "largest translation error [mm]"),
        (axes[1], "largest_orientation_mrad", "largest orientation error [mrad]"),
    ):
        ax.plot(epsilons, [sweep["rows"][e][key] for e in epsilons], "o-", color=COLOURS[0], label="ours")
        ax.axhline(sweep["drake"][key], color=COLOURS[3], ls="--", label=DRAKE)
        ax.axvline(DROP_IN_IK.epsilon, color="0.5", ls=":", lw=1, label="the default epsilon")
        ax.set_xlabel("epsilon, the size of the singular region")
        ax.set_ylabel(label)
    axes[1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def render_hold(side_by_side: list[dict]) -> list[str]:
    def fmt(x) -> str:
        return "never" if x is None else f"{x:.3g}"

    lines = ["## Out of reach: the drop-in holds still", ""]
    lines += [
        "The scenarios above whose target is out of reach, joint by joint. Toward a target at rest, the drop-in takes "
        "a step only as far as it lowers the pose error (`descent_at_rest`), so it settles where it can lower it no "
        f"more. From {fmt(SETTLE_S)} s after its status first says stalled to the end: the largest joint speed "
        "(fraction of its limit) and the number of times a joint's velocity changes sign.",
        "",
        "| scenario, controller | stalled from [s] | largest joint speed / limit after | sign changes after "
        "| final translation error [mm] | final orientation error [mrad] |",
        "|---|---|---|---|---|---|",
    ]
    for result in out_of_reach(side_by_side):
        for name, measures in hold_measures(result).items():
            row = result["rows"][name]
            lines.append(
                f"| {table_cell(result['scenario'].name + ': ' + name)} | {fmt(measures['stalled_s'])} "
                f"| {fmt(measures['largest_speed_fraction'])} | {fmt(measures['sign_changes'])} "
                f"| {fmt(row['final_translation_mm'])} | {fmt(row['final_orientation_mrad'])} |"
            )
    lines += ["", "![joint velocities out of reach](figures/any_robot_out_of_reach.png)", ""]
    return lines


def render_epsilons(sweep: dict) -> list[str]:
    drake = sweep["drake"]
    lines = ["## Trajectory 1: the size of the singular region against the errors", ""]
    lines += [
        "The drop-in's defaults on the IRb 2000's Trajectory 1 (as in the last section), each with another "
        f"`epsilon`; the default is the paper's {DROP_IN_IK.epsilon:g}. Drake's integrator: largest translation "
        f"error {drake['largest_translation_mm']:.3g} mm, largest orientation error "
        f"{drake['largest_orientation_mrad']:.3g} mrad.",
        "",
        "| epsilon | largest translation error [mm] | largest orientation error [mrad] |",
        "|---|---|---|",
    ]
    for epsilon, row in sweep["rows"].items():
        lines.append(f"| {epsilon:g} | {row['largest_translation_mm']:.3g} | {row['largest_orientation_mrad']:.3g} |")
    lines.append("")
    if sweep["meets"]:
        chosen = ", ".join(f"{e:g}" for e in sweep["meets"])
        best = min(sweep["meets"], key=lambda e: sweep["rows"][e]["largest_orientation_mrad"])
        lines += [
            f"With `epsilon` = {chosen} the largest orientation error is within twice Drake's and the largest "
            f"translation error below Drake's; the least orientation error is at {best:g}: "
            f"`DampedLeastSquaresParameters(dataclasses.replace(DROP_IN_IK, epsilon={best:g}))`. A smaller "
            "singular region damps less, and the speed limits, which scale the whole increment as Drake's QP scales "
            "its velocity, then keep the motion's direction. The default stays the paper's.",
            "",
        ]
    else:
        lines += [
            "No `epsilon` tried brings the orientation error within twice Drake's with a smaller translation error.",
            "",
        ]
    lines += ["![errors against epsilon](figures/any_robot_epsilon.png)", ""]
    return lines


def render(results: list[dict], weightings: list[tuple[str, dict]], side_by_side: list[dict], paper: list[dict]) -> str:
    def fmt(x: float, digits: int = 3) -> str:
        return f"{x:.{digits}g}"

    def vector(x: np.ndarray) -> str:
        return "[" + ", ".join(f"{v:.4f}" for v in x) + "]"

    lines = ["# Any robot: the paper's controller beside Drake's differential IK", ""]
    lines += ["Generated by `python scripts/any_robot.py --docs docs`; every number below is computed by it.", ""]
    lines += [
        f"Each arm moves in {fmt(DURATION_S)} s from the pose of q0 to the pose of q1, {fmt(START_OFFSET_RAD)} rad "
        f"on either side of the singular configuration q_s in one joint: a `PiecewisePose` of a straight line "
        f"(a cubic, at rest at both ends) and a constant-rate rotation. The exact solution passes close to q_s "
        f"halfway. Control period "
        f"{fmt(CONTROL_PERIOD_S * 1e3)} ms; our feedback gain K = {fmt(FEEDBACK_GAIN)} 1/s.",
        "",
    ]
    for result in results:
        arm, model = result["arm"], result["model"]
        lines += [f"## {arm.name} ({model.num_joints} joints)", ""]
        names = ", ".join(f"`{n}`" for n in model.joint_names)
        lines += [
            f"- joints: {names}",
            f"- q_s [rad]: {vector(result['q_singular'])}; sigma6 there {result['sigma6_singular']:.2e}",
            f"- line length {fmt(result['length_m'])} m, rotation {fmt(result['rotation_rad'])} rad",
            f"- start q0 [rad]: {vector(result['q0'])}",
            f"- Drake's integrator reports `stuck`: {stuck_intervals(result['t'], result['stuck'])}",
            "",
            "| controller | final translation error [mm] | largest translation error [mm] "
            "| final orientation error [mrad] | peak joint speed / limit | min sigma6 of J |",
            "|---|---|---|---|---|---|",
        ]
        for name, row in result["rows"].items():
            lines.append(
                f"| {table_cell(name)} | {fmt(row['final_translation_mm'])} | {fmt(row['largest_translation_mm'])} "
                f"| {fmt(row['final_orientation_mrad'])} | {fmt(row['peak_speed_fraction'])} "
                f"| {row['min_sigma6']:.2e} |"
            )
        lines.append("")
    lines += ["![errors and sigma6](figures/any_robot.png)", ""]
    lines += ["## Trajectory 1 of the IRb 2000: wrist weighting against the singular direction", ""]
    lines += [
        "| case, ik.weighting | final translation error [mm] | final orientation error [mrad] "
        "| peak joint speed / limit | min sigma6 |",
        "|---|---|---|---|---|",
    ]
    for name, s in weightings:
        lines.append(
            f"| {table_cell(name)} | {fmt(1e3 * s['final_translation_error_m'])} "
            f"| {fmt(1e3 * s['final_orientation_error_rad'])} | {fmt(max(s['peak_speed_fraction_of_limit']))} "
            f"| {s['min_sigma6']:.2e} |"
        )
    lines.append("")
    lines += ["## Side by side: the drop-in's defaults against Drake's integrator", ""]
    lines += [
        "Ours runs with `DampedLeastSquaresParameters()` (the feedback shaped along the singular directions only, "
        "the joint ranges in the solve); both get the same range and speed limits and the same posture task. Each "
        f"target is reached along a {fmt(MOVE_S)} s line (at rest at both ends) with the orientation held, and then "
        "held still until the end. A sample is at "
        "a limit when a joint runs at its speed limit or sits on its range bound.",
        "",
        "| scenario, controller | final translation error [mm] | final orientation error [mrad] "
        "| largest translation error [mm] | peak joint speed / limit | time at a limit [s] | status at the end |",
        "|---|---|---|---|---|---|---|",
    ]
    for result in side_by_side:
        for name, row in result["rows"].items():
            lines.append(
                f"| {table_cell(result['scenario'].name + ': ' + name)} | {fmt(row['final_translation_mm'])} "
                f"| {fmt(row['final_orientation_mrad'])} | {fmt(row['largest_translation_mm'])} "
                f"| {fmt(row['peak_speed_fraction'])} | {fmt(row['time_at_limit_s'])} | {table_cell(row['status'])} |"
            )
    lines.append("")
    lines += ["## The paper's trajectories on the IRb 2000: its law, the drop-in's defaults and Drake's integrator", ""]
    lines += [
        "The IRb 2000 from `models/irb2000.urdf` through MultibodyPlant follows each case's line (a `PiecewisePose` "
        f"through its samples at every period), and then holds its end for {fmt(HOLD_S)} s. Errors are against "
        "the line at every sample; all three controllers get the URDF's range and speed limits.",
        "",
        "| case, controller | largest translation error [mm] | largest orientation error [mrad] "
        "| final translation error [mm] | final orientation error [mrad] | peak joint speed / limit |",
        "|---|---|---|---|---|---|",
    ]
    for result in paper:
        for name, row in result["rows"].items():
            lines.append(
                f"| {table_cell(result['case'].name + ': ' + name)} | {fmt(row['largest_translation_mm'])} "
                f"| {fmt(row['largest_orientation_mrad'])} | {fmt(row['final_translation_mm'])} "
                f"| {fmt(row['final_orientation_mrad'])} | {fmt(row['peak_speed_fraction'])} |"
            )
    lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--docs", type=Path, help="write any_robot.md and figures/any_robot.png into this folder")
    args = parser.parse_args(argv)
    logging.getLogger("drake").setLevel(logging.ERROR)  # the URDFs' unsupported tags, once per parse
    docs = check_docs_dir("--docs", args.docs) if args.docs else None
    results = [run_arm(arm) for arm in ARMS]
    weightings = trajectory1_weightings()
    side_by_side = [run_scenario(scenario) for scenario in SCENARIOS]
    sweep = trajectory1_epsilons()
    text = render(results, weightings, side_by_side, [run_paper_trajectory(name) for name in PAPER_TRAJECTORIES])
    text += "\n" + "\n".join(render_hold(side_by_side) + render_epsilons(sweep))
    if docs is None:
        print(text)
        return 0
    outputs = {
        "any_robot.md": text_writer(text),
        "figures/any_robot.png": lambda p: figure(results, p),
        "figures/any_robot_out_of_reach.png": lambda p: hold_figure(side_by_side, p),
        "figures/any_robot_epsilon.png": lambda p: epsilon_figure(sweep, p),
    }
    write_into(docs, outputs)
    print(f"wrote {docs / 'any_robot.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
