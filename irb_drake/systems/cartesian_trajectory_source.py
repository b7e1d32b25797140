"""CartesianTrajectorySource: the desired end-effector motion as a function of time."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from irb_drake.loop import telemetry
from irb_drake.motion.blended_line import desired_motion_at


class CartesianTrajectorySource(LeafSystem):
    """Linear segment with parabolic blends from ``p0`` by ``dp``, constant orientation.

    .. code-block:: text

                                  ┌──> desired_position     (3) [m]
        CartesianTrajectorySource ├──> desired_orientation  (9) R_d, row-major
                                  ├──> desired_velocity     (6) [m/s; rad/s]
                                  └──> telemetry            (9) desired_position, then desired_velocity

    Outputs depend on time only: ``p_d(t) = p0 + s(t) dp``, ``R_d = R0``,
    ``v_d(t) = [s_dot(t) dp; 0]`` with ``s`` from
    :func:`irb_drake.motion.blended_line.path_parameter`, all in the base frame.
    ``telemetry`` holds both time-varying outputs, from one call into Python per period
    (:func:`irb_drake.sim.builders.connect_desired_motion` cuts it with a C++ ``Demultiplexer``).
    """

    def __init__(self, p0_m: np.ndarray, R0: np.ndarray, dp_m: np.ndarray, duration_s: float, blend_s: float):
        super().__init__()
        self.set_name("cartesian_trajectory")
        self._p0 = np.array(p0_m, dtype=float)
        self._R0 = np.array(R0, dtype=float).reshape(9)
        self._dp = np.array(dp_m, dtype=float)
        self._duration_s = float(duration_s)
        self._blend_s = float(blend_s)
        time_only = {self.time_ticket()}
        self._position = self.DeclareVectorOutputPort(
            "desired_position", 3, self._calc_position, prerequisites_of_calc=time_only
        )
        self._orientation = self.DeclareVectorOutputPort(
            "desired_orientation", 9, self._calc_orientation, prerequisites_of_calc={self.nothing_ticket()}
        )
        self._velocity = self.DeclareVectorOutputPort(
            "desired_velocity", 6, self._calc_velocity, prerequisites_of_calc=time_only
        )
        slices = telemetry.source_slices()
        self._at_position, self._at_velocity = slices["desired_position"], slices["desired_velocity"]
        size = self._at_velocity.stop
        self.DeclareVectorOutputPort("telemetry", size, self._calc_telemetry, prerequisites_of_calc=time_only)

    def _motion_into(self, context: Context, p: np.ndarray, v: np.ndarray) -> None:
        """``p_d`` and ``v_d`` at the context's time, into ``p`` and ``v``; each port computes both (one
        compiled call, cheaper than a cache entry's call from Drake) and keeps its own."""
        desired_motion_at(context.get_time(), self._p0, self._dp, self._duration_s, self._blend_s, p, v)

    def _calc_position(self, context: Context, output: BasicVector):
        self._motion_into(context, output.get_mutable_value(), np.empty(6))

    def _calc_orientation(self, context: Context, output: BasicVector):
        output.SetFromVector(self._R0)

    def _calc_velocity(self, context: Context, output: BasicVector):
        self._motion_into(context, np.empty(3), output.get_mutable_value())

    def _calc_telemetry(self, context: Context, output: BasicVector):
        values = output.get_mutable_value()
        self._motion_into(context, values[self._at_position], values[self._at_velocity])
