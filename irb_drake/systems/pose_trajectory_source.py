"""PoseTrajectorySource: the desired end-effector motion from a Drake pose trajectory."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import BasicVector, Context, LeafSystem
from pydrake.trajectories import PiecewisePose, Trajectory

from irb_drake.systems._cache import declare_cached


class PoseTrajectorySource(LeafSystem):
    """A pose trajectory (a ``PiecewisePose``, or any ``Trajectory`` of 4 x 4 transforms) as the desired motion.

    .. code-block:: text

                             ┌──> X_AE_desired         RigidTransform (Drake's integrator, ours)
        PoseTrajectorySource ├──> desired_position     (3) [m]
                             ├──> desired_orientation  (9) R_d, row-major
                             └──> desired_velocity     (6) [m/s; rad/s]

    The vector ports are those of :class:`~irb_drake.systems.DampedLeastSquaresIK` and
    :class:`~irb_drake.systems.CartesianTrajectorySource`; the velocity is the trajectory's own
    derivative (``PiecewisePose.GetVelocity``, or from ``dT/dt`` as ``[dp/dt; w]`` with
    ``[w]x = dR/dt R^T``), zero before its start and after its end, where the pose is held.
    """

    def __init__(self, trajectory: Trajectory):
        super().__init__()
        if not isinstance(trajectory, PiecewisePose) and (trajectory.rows(), trajectory.cols()) != (4, 4):
            shape = f"{trajectory.rows()} x {trajectory.cols()}"
            raise ValueError(f"trajectory: a pose trajectory has 4 x 4 values, got {shape}")
        self.set_name("pose_trajectory")
        self._trajectory = trajectory
        self._motion = declare_cached(self, "desired motion", self._compute_motion, {self.time_ticket()})
        depends = {self._motion.ticket()}
        self.DeclareAbstractOutputPort(
            "X_AE_desired", lambda: AbstractValue.Make(RigidTransform()), self._calc_pose, prerequisites_of_calc=depends
        )

        def output(name: str, size: int, index: int):
            def calc(context: Context, out: BasicVector):
                out.SetFromVector(self._motion.Eval(context)[index])

            self.DeclareVectorOutputPort(name, size, calc, prerequisites_of_calc=depends)

        output("desired_position", 3, 1)
        output("desired_orientation", 9, 2)
        output("desired_velocity", 6, 3)

    def _compute_motion(self, context: Context):
        trajectory, t = self._trajectory, context.get_time()
        inside = trajectory.start_time() <= t <= trajectory.end_time()
        if isinstance(trajectory, PiecewisePose):
            X = trajectory.GetPose(t)
            V = np.asarray(trajectory.GetVelocity(t)).reshape(6)  # Drake's [w; v]
            velocity = np.concatenate([V[3:], V[:3]])
        else:
            T = np.asarray(trajectory.value(t))
            X = RigidTransform(RotationMatrix(T[:3, :3]), T[:3, 3])
            dT = np.asarray(trajectory.EvalDerivative(t, 1))
            W = dT[:3, :3] @ T[:3, :3].T
            velocity = np.concatenate([dT[:3, 3], [W[2, 1], W[0, 2], W[1, 0]]])
        if not inside:
            velocity = np.zeros(6)
        return X, np.array(X.translation()), np.array(X.rotation().matrix()).reshape(9), velocity

    def _calc_pose(self, context: Context, out: AbstractValue):
        out.set_value(self._motion.Eval(context)[0])
