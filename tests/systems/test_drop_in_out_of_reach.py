"""The drop-in held on a target out of reach: it settles and holds still, at a local minimum of the pose error."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import DifferentialInverseKinematicsIntegrator
from pydrake.trajectories import PiecewisePose
from scipy.optimize import least_squares

from irb_drake.loop.tracking_status import IKStatus
from irb_drake.studies.side_by_side import simulate_side_by_side
from irb_drake.systems import DampedLeastSquaresIntegrator

from ..arms import UR5, UR5_OUT_OF_REACH_START, T, drake_parameters, plant_of, pose

DURATION_S = 4.0


def pose_error(X: RigidTransform, X_d: RigidTransform) -> np.ndarray:
    """e of the paper's eq. 26: ``[p_d - p; 1/2 (n x n_d + s x s_d + a x a_d)]``, written out here."""
    R, R_d = X.rotation().matrix(), X_d.rotation().matrix()
    e_o = 0.5 * sum(np.cross(R[:, i], R_d[:, i]) for i in range(3))
    return np.concatenate([X_d.translation() - X.translation(), e_o])


def test_held_on_a_target_out_of_reach_the_arm_holds_still_at_a_local_minimum_of_the_error():
    """A UR5 asked for a target 1 m away along x (a 1 s line, then at rest).  Once the status says stalled, within
    0.5 s every joint runs below 1% of its speed limit and no joint velocity changes sign again; the pose it holds
    is a local minimum of ``|e|^2`` (scipy's least squares from there, on MultibodyPlant's kinematics, lowers it by
    less than 1e-6 of itself), nearer the target than where Drake's integrator ends, by the same measure.  Fails
    before the fix: every joint's velocity flipped sign every step or two, joints 1 and 6 near their limits."""
    plant = plant_of(UR5)
    E = plant.GetFrameByName("tool0")
    ours = DampedLeastSquaresIntegrator(plant, E, T)
    model = ours.model
    drake = DifferentialInverseKinematicsIntegrator(
        plant, E, T, drake_parameters(plant, model, model.lower_limits_rad, model.upper_limits_rad)
    )
    X0 = pose(plant, "tool0", UR5_OUT_OF_REACH_START)
    X1 = RigidTransform(X0.rotation(), X0.translation() + np.array([1.0, 0.0, 0.0]))
    t = np.arange(round(DURATION_S / T) + 1) * T
    s = np.clip(t, 0.0, 1.0)
    line = [RigidTransform(X0.rotation(), X0.translation() + (3 * u**2 - 2 * u**3) * np.array([1.0, 0, 0])) for u in s]
    statuses: list[IKStatus] = []
    _, q, _ = simulate_side_by_side(
        PiecewisePose.MakeLinear(list(t), line),
        {"ours": ours, "drake": drake},
        UR5_OUT_OF_REACH_START,
        DURATION_S,
        on_sample=lambda k, context: statuses.append(ours.status(ours.GetMyContextFromRoot(context))),
    )
    stalled = statuses.index(IKStatus.STALLED)
    assert t[stalled] < DURATION_S - 1.0
    settled = stalled + round(0.5 / T)
    velocity = np.diff(q["ours"], axis=0) / T  # velocity[k] moves sample k to k + 1
    speed_fraction = np.abs(velocity[settled:]) / model.speed_limits_rad_s
    assert speed_fraction.max() <= 0.01
    moving = velocity[settled:]
    flips = np.sign(moving[1:]) * np.sign(moving[:-1]) < 0
    assert not flips.any(), f"sign flips in joints {sorted(set(np.nonzero(flips)[1] + 1))}"
    assert all(status == IKStatus.STALLED for status in statuses[stalled:])

    def residual(q_rad: np.ndarray) -> np.ndarray:
        return pose_error(pose(plant, "tool0", q_rad), X1)

    held = q["ours"][-1]
    f_held = float(residual(held) @ residual(held))
    lowest = least_squares(residual, held, bounds=(model.lower_limits_rad, model.upper_limits_rad), xtol=1e-15)
    assert f_held - float(lowest.fun @ lowest.fun) <= 1e-6 * f_held
    f_drake = float(residual(q["drake"][-1]) @ residual(q["drake"][-1]))
    assert f_held <= f_drake
