"""How fast the Diagrams run: the Trajectory 1 Diagram's real-time factor with and without its loggers, Drake's
integrator's on the same line, the cost of a Python crossing, and the start time of a run in a new process."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from irb_drake.bench.cycle_cost import irb2000_plant
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.model.robot import CONTROL_PERIOD_S


def _realtime(walls_s: list[float], steps: int) -> dict:
    wall = float(np.median(walls_s))
    simulated = steps * CONTROL_PERIOD_S
    return {
        "wall_s": wall,
        "realtime_factor": simulated / wall,
        "realtime_factor_range": [simulated / max(walls_s), simulated / min(walls_s)],
        "per_step_us": wall / steps * 1e6,
        "steps": steps,
        "repeats": len(walls_s),
    }


def bench_realtime(repeats: int = 5) -> dict:
    """Real-time factors of the Trajectory 1 Diagram (1.5 s simulated), with and without its loggers, and of
    Drake's integrator (:func:`drake_integrator_run`): medians of ``repeats`` runs after one warm-up each.

    Each wall time is the Simulator's ``AdvanceTo`` alone, as for Drake's integrator. With full logging, the
    time then taken to read the log into the named signals, those computed after the run included
    (:meth:`~irb_drake.sim.builders.CaseDiagram.collect_logs`), is ``logs_s``, and
    ``realtime_factor_with_logs`` counts it in.

    The three take turns, repeat after repeat, so that a change of this machine's speed during the
    measurement reaches all three alike rather than the one measured last.
    """
    from pydrake.systems.analysis import Simulator

    from irb_drake.io.cases import step_count
    from irb_drake.sim.builders import build_case_diagram

    case = BUILTIN_CASES["traj1-wdls"]
    steps = step_count(case.duration)
    loggers = {}
    logs_s: list[float] = []

    def ours(log: bool) -> float:
        built = build_case_diagram(case, log=log)
        loggers[log] = len(built.loggers)
        simulator = Simulator(built.diagram)
        simulator.Initialize()
        start = time.perf_counter()
        simulator.AdvanceTo((steps + 0.5) * CONTROL_PERIOD_S)
        wall = time.perf_counter() - start
        if log:
            start = time.perf_counter()
            logs = built.collect_logs(simulator.get_context())
            logs_s.append(time.perf_counter() - start)
            if len(logs["t"]) != steps + 1:
                raise RuntimeError(f"expected {steps + 1} samples, got {len(logs['t'])}")
        return wall

    runs = {
        "ours_full_logging": lambda: ours(True),
        "ours_without_loggers": lambda: ours(False),
        "drake_integrator": drake_integrator_run(),
    }
    walls: dict[str, list[float]] = {key: [] for key in runs}
    for repeat in range(repeats + 1):
        for key, run in runs.items():
            wall = run()
            if repeat:  # the first of each is the warm-up
                walls[key].append(wall)
    out = {key: _realtime(walls[key], steps) for key in runs}
    for key, log in (("ours_full_logging", True), ("ours_without_loggers", False)):
        out[key]["loggers"] = loggers[log]
        out[key]["python_callbacks_per_step"] = python_callbacks_per_step(log)
    logged = out["ours_full_logging"]
    logged["logs_s"] = float(np.median(logs_s[1:]))
    logged["realtime_factor_with_logs"] = _realtime(
        [wall + read for wall, read in zip(walls["ours_full_logging"], logs_s[1:], strict=True)], steps
    )["realtime_factor"]
    return out


def python_callbacks_per_step(log: bool) -> float:
    """How many times per period Drake's C++ calls a Python function of the Trajectory 1 Diagram (its
    updates, output ports and cache entries), counted by cProfile as calls whose caller is pydrake."""
    import cProfile
    import pstats

    from pydrake.systems.analysis import Simulator

    from irb_drake.io.cases import step_count
    from irb_drake.sim.builders import build_case_diagram

    case = BUILTIN_CASES["traj1-wdls"]
    steps = step_count(case.duration)
    simulator = Simulator(build_case_diagram(case, log=log).diagram)
    simulator.Initialize()
    profile = cProfile.Profile()
    profile.enable()
    simulator.AdvanceTo((steps + 0.5) * CONTROL_PERIOD_S)
    profile.disable()
    calls = 0
    for *_, callers in pstats.Stats(profile).stats.values():  # type: ignore[attr-defined]
        calls += sum(v[0] for c, v in callers.items() if c[0] == "~" and "pydrake" in c[2])
    return calls / steps


def bench_python_crossing(periods: int = 2000) -> dict:
    """What one call from Drake's C++ into Python costs per period [us], in a system that does nothing else:
    an empty Python periodic update, and a Python output port logged by a ``VectorLogSink`` (against the same
    system's C++ state output port logged)."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder, LeafSystem
    from pydrake.systems.primitives import LogVectorOutput

    def per_period_us(update: bool, port: str | None) -> float:
        system = LeafSystem()
        state = system.DeclareDiscreteState(6)
        if update:
            system.DeclarePeriodicDiscreteUpdateEvent(CONTROL_PERIOD_S, 0.0, lambda context, values: None)
        builder = DiagramBuilder()
        if port == "python":
            out = system.DeclareVectorOutputPort(
                "y", 6, lambda context, output: None, prerequisites_of_calc={system.time_ticket()}
            )
        elif port == "state":
            out = system.DeclareStateOutputPort("y", state)
        builder.AddSystem(system)
        if port:
            LogVectorOutput(out, builder, CONTROL_PERIOD_S)
        simulator = Simulator(builder.Build())
        simulator.Initialize()
        start = time.perf_counter()
        simulator.AdvanceTo((periods + 0.5) * CONTROL_PERIOD_S)
        return (time.perf_counter() - start) / periods * 1e6

    return {
        "update_us": per_period_us(True, None) - per_period_us(False, None),
        "output_port_us": per_period_us(False, "python") - per_period_us(False, "state"),
        "periods": periods,
    }


def drake_integrator_run() -> Callable[[], float]:
    """Drake's C++ ``DifferentialInverseKinematicsIntegrator`` on ``models/irb2000.urdf``, the anchor: a
    function that builds its Diagram, simulates it and returns the wall time [s] of the simulation.

    The same 12 ms, the same 1.5 s of Trajectory 1 (a straight line between its start and end poses,
    from a ``PiecewisePose`` through a small pose source), the joint speed limits, one ``VectorLogSink``.
    """
    from pydrake.common.value import AbstractValue
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.inverse_kinematics import (
        DifferentialInverseKinematicsIntegrator,
        DifferentialInverseKinematicsParameters,
    )
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder, LeafSystem
    from pydrake.systems.primitives import ConstantValueSource, LogVectorOutput
    from pydrake.trajectories import PiecewisePose

    from irb_drake.io.cases import step_count
    from irb_drake.model.kinematics import kinematics
    from irb_drake.model.robot import IRB2000

    case = BUILTIN_CASES["traj1-wdls"]
    steps = step_count(case.duration)
    plant, _, _ = irb2000_plant()
    start_pose = kinematics(np.array(case.q0))
    rotation = RotationMatrix(start_pose.R)
    path = PiecewisePose.MakeLinear(
        [0.0, case.duration],
        [RigidTransform(rotation, start_pose.p_m), RigidTransform(rotation, start_pose.p_m + np.array(case.dp))],
    )

    class PoseSource(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareAbstractOutputPort("X_AE", lambda: AbstractValue.Make(RigidTransform()), self._calc)

        def _calc(self, context, output):
            output.set_value(path.GetPose(context.get_time()))

    params = DifferentialInverseKinematicsParameters(6, 6)
    params.set_time_step(CONTROL_PERIOD_S)
    params.set_joint_velocity_limits((-IRB2000.speed_limits, IRB2000.speed_limits))

    def run() -> float:
        builder = DiagramBuilder()
        source = builder.AddSystem(PoseSource())
        integrator = builder.AddSystem(
            DifferentialInverseKinematicsIntegrator(plant, plant.GetFrameByName("tool0"), CONTROL_PERIOD_S, params)
        )
        builder.Connect(source.get_output_port(), integrator.GetInputPort("X_AE_desired"))
        use_state = builder.AddSystem(ConstantValueSource(AbstractValue.Make(False)))
        builder.Connect(use_state.get_output_port(), integrator.GetInputPort("use_robot_state"))
        LogVectorOutput(integrator.get_output_port(), builder, CONTROL_PERIOD_S)
        simulator = Simulator(builder.Build())
        integrator.SetPositions(integrator.GetMyMutableContextFromRoot(simulator.get_mutable_context()), case.q0)
        simulator.Initialize()
        start = time.perf_counter()
        simulator.AdvanceTo((steps + 0.5) * CONTROL_PERIOD_S)
        return time.perf_counter() - start

    return run


def bench_start(repeats: int = 3) -> dict:
    """Wall times [s] of ``irb-drake run traj1-wdls --no-figure`` (the start, the run and its files; not the
    figure's drawing, about a second of matplotlib) and of a bare ``import pydrake.systems``, each in a new
    process, taking turns: the medians of ``repeats`` each, and their difference."""
    import subprocess
    import sys
    import tempfile

    times: dict[str, list[float]] = {"run_s": [], "pydrake_import_s": []}
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(repeats):
            out = str(Path(tmp) / f"r{repeat}")
            run = [sys.executable, "-m", "irb_drake.cli", "run", "traj1-wdls", "--no-figure", "--out", out]
            for key, command in (
                ("run_s", run),
                ("pydrake_import_s", [sys.executable, "-c", "import pydrake.systems"]),
            ):
                start = time.perf_counter()
                subprocess.run(command, check=True, capture_output=True)
                times[key].append(time.perf_counter() - start)
    result = {key: float(np.median(values)) for key, values in times.items()}
    result["over_pydrake_import_s"] = result["run_s"] - result["pydrake_import_s"]
    result["repeats"] = repeats
    return result
