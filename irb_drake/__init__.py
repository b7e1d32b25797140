"""Singularity-robust damped least-squares inverse kinematics (Chiaverini, Siciliano, Egeland 1994) in Drake.

The public API, imported from the top (``from irb_drake import DampedLeastSquaresIntegrator``); each name is
loaded when first used, so ``import irb_drake`` alone loads neither Drake nor the compiled engine:

* the drop-in for Drake's differential-IK integrator, :class:`DampedLeastSquaresIntegrator`, and its
  :class:`DampedLeastSquaresParameters`;
* the paper's controller as a LeafSystem, :class:`DampedLeastSquaresIK`, with its law's :class:`IKParameters`;
* the desired pose of a Drake trajectory, :class:`PoseTrajectorySource`, or of the paper's line,
  :class:`CartesianTrajectorySource`; any arm's kinematics from its plant, :class:`PlantKinematics`, and the
  IRb 2000's closed form, :func:`kinematics`; the drop-in's :class:`IKStatus`; :data:`CONTROL_PERIOD_S`;
* the paper's closed loop in a diagram of yours: :func:`add_dls_ik_loop`, :func:`connect_desired_motion`;
* Meshcat on loopback, :func:`start_meshcat`, and an arm drawn in it, :func:`add_robot_visualizer`;
* case studies: :class:`Case`, :data:`BUILTIN_CASES`, :func:`load_case` (a built-in name or a TOML file),
  :func:`build_case_diagram`, :func:`run_case`, and many at once, :func:`simulate_batch`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from irb_drake.compiled import install_engine_finder, install_source_finder, uncompiled, warn_if_stale

if uncompiled():
    install_source_finder()
else:
    install_engine_finder()
    warn_if_stale()

#: Where each public name is defined.
_PUBLIC = {
    "DampedLeastSquaresIntegrator": "irb_drake.systems.damped_least_squares_integrator",
    "DampedLeastSquaresParameters": "irb_drake.systems.damped_least_squares_parameters",
    "DampedLeastSquaresIK": "irb_drake.systems.damped_least_squares_ik",
    "IKParameters": "irb_drake.io.parameters",
    "PoseTrajectorySource": "irb_drake.systems.pose_trajectory_source",
    "PlantKinematics": "irb_drake.model.plant_kinematics",
    "IKStatus": "irb_drake.loop.tracking_status",
    "Case": "irb_drake.io.cases",
    "BUILTIN_CASES": "irb_drake.io.cases",
    "load_case": "irb_drake.io.cases",
    "build_case_diagram": "irb_drake.sim.builders",
    "add_dls_ik_loop": "irb_drake.sim.builders",
    "connect_desired_motion": "irb_drake.sim.builders",
    "CartesianTrajectorySource": "irb_drake.systems.cartesian_trajectory_source",
    "kinematics": "irb_drake.model.kinematics",
    "CONTROL_PERIOD_S": "irb_drake.model.robot",
    "start_meshcat": "irb_drake.viz.meshcat_robot",
    "add_robot_visualizer": "irb_drake.viz.meshcat_robot",
    "run_case": "irb_drake.sim.simulation",
    "simulate_batch": "irb_drake.loop.batch",
}

__all__ = [
    "BUILTIN_CASES",
    "CONTROL_PERIOD_S",
    "CartesianTrajectorySource",
    "Case",
    "DampedLeastSquaresIK",
    "DampedLeastSquaresIntegrator",
    "DampedLeastSquaresParameters",
    "IKParameters",
    "IKStatus",
    "PlantKinematics",
    "PoseTrajectorySource",
    "__version__",
    "add_dls_ik_loop",
    "add_robot_visualizer",
    "build_case_diagram",
    "connect_desired_motion",
    "kinematics",
    "load_case",
    "run_case",
    "simulate_batch",
    "start_meshcat",
]

if TYPE_CHECKING:  # what an IDE and mypy read; at run time, __getattr__ loads each name when first asked
    from irb_drake.io.cases import BUILTIN_CASES, Case, load_case
    from irb_drake.io.parameters import IKParameters
    from irb_drake.loop.batch import simulate_batch
    from irb_drake.loop.tracking_status import IKStatus
    from irb_drake.model.kinematics import kinematics
    from irb_drake.model.plant_kinematics import PlantKinematics
    from irb_drake.model.robot import CONTROL_PERIOD_S
    from irb_drake.sim.builders import add_dls_ik_loop, build_case_diagram, connect_desired_motion
    from irb_drake.sim.simulation import run_case
    from irb_drake.systems.cartesian_trajectory_source import CartesianTrajectorySource
    from irb_drake.systems.damped_least_squares_ik import DampedLeastSquaresIK
    from irb_drake.systems.damped_least_squares_integrator import DampedLeastSquaresIntegrator
    from irb_drake.systems.damped_least_squares_parameters import DampedLeastSquaresParameters
    from irb_drake.systems.pose_trajectory_source import PoseTrajectorySource
    from irb_drake.viz.meshcat_robot import add_robot_visualizer, start_meshcat

    __version__: str


def __getattr__(name: str):
    if name == "__version__":
        from irb_drake.build import package_version

        return package_version()
    if name in _PUBLIC:
        value = getattr(importlib.import_module(_PUBLIC[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'irb_drake' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
