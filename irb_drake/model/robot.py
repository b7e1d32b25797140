"""The ABB IRb 2000 kinematic table: the one place its numbers live.

Everything else (closed-form kinematics, the URDF in ``models/``, joint
limits used by the servo and the controller) is derived from :data:`IRB2000`.

Source: ``docs/method.md`` section 1, Craig's modified Denavit-Hartenberg
convention, ``T_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i)``
with ``theta_i = q_i + theta_offset_i``.  The base frame sits at the shoulder
(intersection of the joint 1 and joint 2 axes), z up; the end-effector frame is
frame 6, the flange point 0.100 m past the wrist centre along the approach axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The paper's control period: joint increments are sent every 12 ms (Section V-A).
CONTROL_PERIOD_S = 0.012

NUM_JOINTS = 6


@dataclass(frozen=True)
class DHRow:
    """One row of the modified Denavit-Hartenberg table (units: m, rad)."""

    a_m: float  # a_{i-1}
    alpha_rad: float  # alpha_{i-1}
    d_m: float  # d_i
    theta_offset_rad: float  # theta_i = q_i + theta_offset_rad


@dataclass(frozen=True)
class RobotTable:
    """Kinematic table, joint ranges and speed limits of a six-joint arm.

    Arrays are indexed by joint 0..5 in code (joints 1..6 for a reader).
    """

    name: str
    dh: tuple[DHRow, ...]
    q_min_rad: tuple[float, ...]
    q_max_rad: tuple[float, ...]
    qdot_max_rad_s: tuple[float, ...]

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower joint limits [rad], shape (6,)."""
        return np.array(self.q_min_rad)

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper joint limits [rad], shape (6,)."""
        return np.array(self.q_max_rad)

    @property
    def speed_limits(self) -> np.ndarray:
        """Joint speed limits [rad/s], shape (6,)."""
        return np.array(self.qdot_max_rad_s)

    @property
    def a2_m(self) -> float:
        """Upper-arm length a2 [m] (row 3's a_{i-1})."""
        return self.dh[2].a_m

    @property
    def a3_m(self) -> float:
        """Elbow offset a3 [m] (row 4's a_{i-1})."""
        return self.dh[3].a_m

    @property
    def d4_m(self) -> float:
        """Forearm length d4 [m], elbow to wrist centre."""
        return self.dh[3].d_m

    @property
    def d6_m(self) -> float:
        """Wrist centre to flange d6 [m]."""
        return self.dh[5].d_m


_HALF_PI = np.pi / 2

#: The reconstructed table of ``docs/method.md`` (section 1).
IRB2000 = RobotTable(
    name="irb2000",
    dh=(
        DHRow(a_m=0.0, alpha_rad=0.0, d_m=0.0, theta_offset_rad=_HALF_PI),
        DHRow(a_m=0.0, alpha_rad=_HALF_PI, d_m=0.0, theta_offset_rad=_HALF_PI),
        DHRow(a_m=0.710, alpha_rad=0.0, d_m=0.0, theta_offset_rad=_HALF_PI),
        DHRow(a_m=0.125, alpha_rad=_HALF_PI, d_m=0.850, theta_offset_rad=0.0),
        DHRow(a_m=0.0, alpha_rad=_HALF_PI, d_m=0.0, theta_offset_rad=0.0),
        DHRow(a_m=0.0, alpha_rad=-_HALF_PI, d_m=0.100, theta_offset_rad=0.0),
    ),
    q_min_rad=(-0.99, -0.85, -2.72, -3.43, -2.00, -3.14),
    q_max_rad=(0.99, 0.85, -0.49, 3.43, 2.00, 3.14),
    qdot_max_rad_s=(2.01, 2.01, 2.01, 4.89, 5.24, 5.24),
)
