"""Post-processing of run logs for the reproduction report (pure functions)."""

from __future__ import annotations

import numpy as np

from irb_drake.control.weighting import weighted_jacobians
from irb_drake.io.cases import Case
from irb_drake.model.inverse_kinematics import inverse_kinematics
from irb_drake.model.kinematics import kinematics
from irb_drake.model.robot import IRB2000, RobotTable


def desired_path_configurations(case: Case, p_desired_m: np.ndarray, robot: RobotTable = IRB2000) -> np.ndarray:
    """Configurations that realise the desired poses exactly (closed-form IK), shape (N, 6).

    Each sample's solution is the one nearest the previous sample's, starting
    from ``q0``, so the path is followed continuously (through a wrist flip
    where it passes close to the singularity).
    """
    q = np.array(case.q0)
    R_d = kinematics(q, robot).R
    out = np.empty((len(p_desired_m), 6))
    for k, p in enumerate(p_desired_m):
        q = inverse_kinematics(p, R_d, q, robot).q_rad
        out[k] = q
    return out


def desired_path_sigma6(case: Case, logs: dict[str, np.ndarray], robot: RobotTable = IRB2000) -> np.ndarray:
    """Smallest singular value of ``W J`` on the desired path, with the run's weight, shape (N,)."""
    q_path = desired_path_configurations(case, logs["p_desired"], robot)
    J = weighted_jacobians(kinematics(q_path, robot).J, logs["wrist_weight"])
    return np.linalg.svd(J, compute_uv=False)[:, -1]


def singular_region(logs: dict[str, np.ndarray], epsilon: float) -> np.ndarray:
    """Samples inside the controller's singular region, where the estimate sigma6_hat < epsilon."""
    return logs["sigma_estimates"][:, 1] < epsilon
