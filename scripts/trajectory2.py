"""Trajectory 2 of the paper (Section V-B): near the shoulder and through the wrist singularity.

Runs the DLS scheme with both singular-value estimates (case a) and with the
sigma6 estimate only (case b) through :func:`irb_drake.sim.simulation.run_case`,
and prints when the estimator detected the crossings of sigma5 and sigma6:

    python scripts/trajectory2.py
"""

from __future__ import annotations

import numpy as np

from irb_drake.io.cases import Case
from irb_drake.io.parameters import IKParameters
from irb_drake.sim.simulation import run_case

Q0 = (0.0, 0.7893, -np.pi / 2, np.pi / 2, -0.05, 0.0)  # rad
DP = (0.1, 0.1, 0.0)  # m


def main() -> None:
    for label, estimator in (("a) sigma5 and sigma6", "two"), ("b) sigma6 only", "one")):
        params = IKParameters(scheme="dls", epsilon=0.04, lambda_max=0.04, estimator=estimator)
        result = run_case(Case(f"traj2-{estimator}", Q0, DP, duration=1.0, blend=0.15, ik=params))
        s = result.summary
        crossings = ", ".join(f"{t:.3f} s" for t in s.sigma_crossings_s) or "none detected"
        qdot1 = result.logs["qdot"][:-1, 0]
        print(f"{label}:")
        print(f"  crossings of sigma5 and sigma6: {crossings}")
        print(f"  smallest true sigma6 {s.min_sigma6:.4f} at {s.time_of_min_sigma6_s:.3f} s")
        print(
            f"  joint 1 speed down to {qdot1.min():.2f} rad/s; largest sigma6 estimate error "
            f"{s.max_sigma6_estimate_error:.4f}"
        )
        print(f"  final errors {s.final_translation_error_m:.4f} m, {s.final_orientation_error_rad:.4f} rad")
    print("paper (real robot): a) crossings at 0.15 s and 0.37 s, 0.03 m / 0.015 rad; b) joint 1 saturates at -2 rad/s")


if __name__ == "__main__":
    main()
