"""Trajectory 1 of the paper (Section V-B): a straight line through the wrist singularity.

Builds the Drake diagram by hand from the package's systems, runs the four
schemes (DLS / weighted DLS, without / with feedback) and prints the final
errors and peak joint speeds.  Copy it as a starting point for your own study:

    python scripts/trajectory1.py
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from irb_drake.io.parameters import IKParameters
from irb_drake.model.kinematics import kinematics
from irb_drake.model.robot import CONTROL_PERIOD_S as T
from irb_drake.sim.builders import add_dls_ik_loop, connect_desired_motion
from irb_drake.systems import CartesianTrajectorySource

Q0 = np.array([0.0, np.pi / 12, -np.pi / 2, 0.0, 0.15, 0.0])  # rad
DP = np.array([0.18, 0.45, -0.45])  # m, base frame
DURATION_S, BLEND_S = 1.5, 0.2


def simulate(params: IKParameters) -> dict[str, np.ndarray]:
    builder = DiagramBuilder()
    start = kinematics(Q0)
    source = builder.AddSystem(CartesianTrajectorySource(start.p_m, start.R, DP, DURATION_S, BLEND_S))
    loop = add_dls_ik_loop(builder, params, Q0)
    connect_desired_motion(builder, source, loop.controller)
    logs = {
        "e_t": LogVectorOutput(loop.controller.GetOutputPort("translation_error"), builder, T),
        "e_o": LogVectorOutput(loop.controller.GetOutputPort("orientation_error"), builder, T),
        "qdot": LogVectorOutput(loop.servo.GetOutputPort("joint_velocities"), builder, T),
    }
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(DURATION_S + T / 2)  # the last logged sample is t = 1.5 s
    context = simulator.get_context()
    return {name: logger.FindLog(context).data().T for name, logger in logs.items()}


def main() -> None:
    schemes = {
        "DLS": IKParameters(scheme="dls"),
        "WDLS (w_min = 0.1)": IKParameters(scheme="wdls", w_min=0.1),
        "DLS + feedback (K = 12 I)": IKParameters(scheme="dls", feedback_gain=12.0),
        "WDLS + feedback (K = 12 I)": IKParameters(scheme="wdls", w_min=0.1, feedback_gain=12.0),
    }
    print(f"{'scheme':28s} {'|e_t(tf)| [m]':>14s} {'|e_o(tf)| [rad]':>16s}  peak joint speeds [rad/s]")
    for label, params in schemes.items():
        logs = simulate(params)
        peaks = np.abs(logs["qdot"][:-1]).max(axis=0)
        print(
            f"{label:28s} {np.linalg.norm(logs['e_t'][-1]):14.4f} {np.linalg.norm(logs['e_o'][-1]):16.4f}  "
            + " ".join(f"{x:.2f}" for x in peaks)
        )
    print("paper (real robot): DLS 0.055 m / 0.06 rad, WDLS 0.0025 m / 0.12 rad; with feedback the errors vanish")


if __name__ == "__main__":
    main()
