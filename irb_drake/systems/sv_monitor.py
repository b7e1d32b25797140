"""SingularValueMonitor: full SVD of the Jacobians, for logging only."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from ..kinematics import kinematics
from ..robot import IRB2000, RobotTable
from ..weighting import apply_weighting, wrist_normal
from ._cache import declare_cached


class SingularValueMonitor(LeafSystem):
    """The true singular values, to plot the controller's estimates against.

    .. code-block:: text

        joint_positions (6) ──>┌─────────┐──> singular_values          (6) of W J, descending
        wrist_weight    (1) ──>└─────────┘──> jacobian_singular_values (6) of J, descending

    ``W`` is the weighting matrix of paper eq. 23 built with the controller's
    current weight ``w`` (``w = 1`` gives ``W = I``).  The controller itself
    never computes an SVD after t = 0; this system is for diagnostics.
    """

    def __init__(self, robot: RobotTable = IRB2000):
        super().__init__()
        self.set_name("singular_value_monitor")
        self._robot = robot
        self._q = self.DeclareVectorInputPort("joint_positions", 6)
        self._w = self.DeclareVectorInputPort("wrist_weight", 1)
        self._kinematics = declare_cached(
            self, "kinematics", lambda c: kinematics(self._q.Eval(c), self._robot), {self._q.ticket()}
        )
        self.DeclareVectorOutputPort(
            "singular_values",
            6,
            self._calc_weighted,
            prerequisites_of_calc={self._kinematics.ticket(), self._w.ticket()},
        )
        self.DeclareVectorOutputPort(
            "jacobian_singular_values", 6, self._calc_plain, prerequisites_of_calc={self._kinematics.ticket()}
        )

    def _calc_weighted(self, context: Context, output: BasicVector):
        k = self._kinematics.Eval(context)
        J = apply_weighting(wrist_normal(k.z4, k.z5), self._w.Eval(context)[0], k.J)
        output.SetFromVector(np.linalg.svd(J, compute_uv=False))

    def _calc_plain(self, context: Context, output: BasicVector):
        output.SetFromVector(np.linalg.svd(self._kinematics.Eval(context).J, compute_uv=False))
