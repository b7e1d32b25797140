"""MoveIt Servo's singularity handling, re-implemented from its documented behaviour.

Not MoveIt's code: a re-implementation of what ``moveit_servo`` documents for
``velocityScalingFactorForSingularity`` (MoveIt 2; parameters
``lower_singularity_threshold`` = 17, ``hard_stop_singularity_threshold`` = 30,
``leaving_singularity_threshold_multiplier`` = 2):

* the joint velocity is the pseudo-inverse solution ``qdot = J^+ v``;
* the condition number ``kappa = sigma_1 / sigma_6`` of J measures closeness
  to a singularity, and the last left singular vector ``u_6`` points towards it
  (its sign fixed by a small trial step: the direction in which kappa grows);
* moving towards the singularity (``u_6 . v > 0``) the command is scaled by
  ``1 - (kappa - lower) / (hard - lower)`` between the thresholds and halted
  beyond ``hard``; moving away, both thresholds are multiplied by the multiplier.

The condition number mixes metres and radians, so the thresholds depend on
the arm's size: on the IRb 2000 kappa is already about 42 at Trajectory 1's
start.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from irb_drake.io.parameters import IKParameters
from irb_drake.model.kinematics import jacobian
from irb_drake.schemes.catalog import CatalogEntry, velocity_law_controller

LOWER_THRESHOLD = 17.0
HARD_STOP_THRESHOLD = 30.0
LEAVING_MULTIPLIER = 2.0
#: Thresholds for this arm's units: sigma1 is about 2.2 here, so a condition number of 55 means
#: sigma6 = 0.04 (the paper's epsilon) and 220 means sigma6 = 0.01.
ARM_SCALED_THRESHOLDS = {"lower": 55.0, "hard_stop": 220.0}
#: Trial step along u_6 used to tell towards from away (MoveIt divides u_6 by 100).
TRIAL_STEP = 0.01


def singularity_scale(
    q: np.ndarray,
    v: np.ndarray,
    *,
    lower: float = LOWER_THRESHOLD,
    hard_stop: float = HARD_STOP_THRESHOLD,
    leaving_multiplier: float = LEAVING_MULTIPLIER,
) -> tuple[float, float]:
    """The velocity scale in [0, 1] for command ``v`` at ``q``, and the condition number."""
    J = jacobian(q)
    U, s, Vt = np.linalg.svd(J)
    if s[-1] <= 0.0:
        return 0.0, float("inf")
    kappa = s[0] / s[-1]
    toward = U[:, -1]
    q_trial = q + Vt.T @ ((U.T @ (TRIAL_STEP * toward)) / s)
    s_trial = np.linalg.svd(jacobian(q_trial), compute_uv=False)
    if s_trial[0] / s_trial[-1] < kappa:
        toward = -toward
    if float(toward @ v) <= 0.0:  # moving away: more permissive thresholds
        lower, hard_stop = lower * leaving_multiplier, hard_stop * leaving_multiplier
    if kappa >= hard_stop:
        return 0.0, kappa
    if kappa > lower:
        return 1.0 - (kappa - lower) / (hard_stop - lower), kappa
    return 1.0, kappa


def moveit_servo_velocity(q: np.ndarray, v: np.ndarray, **thresholds) -> np.ndarray:
    """``scale * J^+ v`` (see the module docstring)."""
    scale, _ = singularity_scale(q, v, **thresholds)
    if scale == 0.0:
        return np.zeros(6)
    return scale * np.linalg.lstsq(jacobian(q), v, rcond=None)[0]


def _controller(params: IKParameters) -> LeafSystem:
    return velocity_law_controller("moveit_servo_scaling", moveit_servo_velocity, params)


def _arm_scaled_controller(params: IKParameters) -> LeafSystem:
    def law(q, v):
        return moveit_servo_velocity(q, v, **ARM_SCALED_THRESHOLDS)

    return velocity_law_controller("moveit_servo_scaling_arm_thresholds", law, params)


RANK = 30
SCHEMES = (
    CatalogEntry(
        "moveit-servo",
        "MoveIt Servo scaling (re-implemented)",
        "J^+ v scaled down as cond(J) goes from 17 to 30 (re-implemented from the documentation)",
        _controller,
    ),
    CatalogEntry(
        "moveit-servo-arm",
        "MoveIt Servo scaling, thresholds for this arm",
        "as above with thresholds 55 and 220: sigma6 = 0.04 and 0.01 at the arm's sigma1 of about 2.2",
        _arm_scaled_controller,
    ),
)
