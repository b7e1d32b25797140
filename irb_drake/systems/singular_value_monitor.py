"""SingularValueMonitor: the singular values of the Jacobians by a full (Jacobi) SVD, for logging only."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from irb_drake.analysis.singular_values import monitor_values, monitor_work_shape
from irb_drake.control import layout
from irb_drake.loop import telemetry
from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel


class SingularValueMonitor(LeafSystem):
    """The true singular values, to plot the controller's estimates against.

    .. code-block:: text

        joint_positions     (n) ──>┌─────────┐──> singular_values          (6) of W J, descending
        wrist_weight        (1) ──>│         │──> jacobian_singular_values (6) of J, descending
        weighting_direction (6) ──>└─────────┘──> telemetry               (12) both, one vector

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
        self._work = np.empty(monitor_work_shape(n))
        inputs = {self._q.ticket(), self._w.ticket(), self._d.ticket()}
        m = layout.solve_size(n)
        self.DeclareVectorOutputPort(
            "singular_values",
            m,
            lambda c, out: out.SetFromVector(self._telemetry.Eval(c)[:m]),
            prerequisites_of_calc=inputs,
        )
        self.DeclareVectorOutputPort(
            "jacobian_singular_values",
            m,
            lambda c, out: out.SetFromVector(self._telemetry.Eval(c)[m:]),
            prerequisites_of_calc=inputs,
        )
        # Computed here; the two ports above read it. Declared last, so those keep their indices.
        self._telemetry = self.DeclareVectorOutputPort(
            "telemetry", telemetry.monitor_size(n), self._calc_telemetry, prerequisites_of_calc=inputs
        )

    def _calc_telemetry(self, context: Context, output: BasicVector):
        """The singular values of ``W J``, then of ``J`` (:func:`monitor_values`), m each."""
        J = np.asarray(self._model.pose_and_jacobian(self._q.Eval(context))[2], dtype=float)
        w = self._w.Eval(context)  # the values go into the port's own vector
        monitor_values(J, w[0], self._d.Eval(context), output.get_mutable_value(), self._work)
