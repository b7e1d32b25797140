"""SingularValueMonitor: full SVD of the Jacobians, for logging only."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from irb_drake.control.weighting import weighted_jacobians
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel
from irb_drake.systems._cache import declare_cached


class SingularValueMonitor(LeafSystem):
    """The true singular values, to plot the controller's estimates against.

    .. code-block:: text

        joint_positions     (n) ──>┌─────────┐──> singular_values          (6) of W J, descending
        wrist_weight        (1) ──>│         │──> jacobian_singular_values (6) of J, descending
        weighting_direction (6) ──>└─────────┘

    ``W = I - (1 - w) d d^T`` is the controller's current weighting (paper eq. 23 for
    the wrist; ``w = 1`` or ``d = 0`` gives ``W = I``).  The controller itself
    never computes an SVD after t = 0; this system is for diagnostics.
    """

    def __init__(self, model: KinematicModel = IRB2000_KINEMATICS):
        super().__init__()
        self.set_name("singular_value_monitor")
        self._model = model
        n = model.num_joints
        self._q = self.DeclareVectorInputPort("joint_positions", n)
        self._w = self.DeclareVectorInputPort("wrist_weight", 1)
        self._d = self.DeclareVectorInputPort("weighting_direction", 6)
        self._jacobian = declare_cached(
            self, "jacobian", lambda c: model.pose_and_jacobian(self._q.Eval(c))[2], {self._q.ticket()}
        )
        self.DeclareVectorOutputPort(
            "singular_values",
            min(6, n),
            self._calc_weighted,
            prerequisites_of_calc={self._jacobian.ticket(), self._w.ticket(), self._d.ticket()},
        )
        self.DeclareVectorOutputPort(
            "jacobian_singular_values", min(6, n), self._calc_plain, prerequisites_of_calc={self._jacobian.ticket()}
        )

    def _calc_weighted(self, context: Context, output: BasicVector):
        J = weighted_jacobians(self._jacobian.Eval(context), self._w.Eval(context)[0], directions=self._d.Eval(context))
        output.SetFromVector(np.linalg.svd(J, compute_uv=False))

    def _calc_plain(self, context: Context, output: BasicVector):
        output.SetFromVector(np.linalg.svd(self._jacobian.Eval(context), compute_uv=False))
