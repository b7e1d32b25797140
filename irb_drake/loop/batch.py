"""The batch engine's driver: many case studies at once on the compiled kernel of :mod:`irb_drake.loop.closed_loop`.

:func:`simulate_batch` turns cases into the kernel's records (:class:`~irb_drake.loop.closed_loop.RunInputs`, the
law's settings a row a run, :class:`~irb_drake.loop.closed_loop.RunLogs`), runs them in blocks on threads, without
the GIL (:func:`~irb_drake.loop.closed_loop.simulate_runs`), and names the logged signals.  A run's logs are bitwise
the Diagram's, and bitwise independent of the other runs in the batch and of the number of threads.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from irb_drake.analysis.singular_values import monitor_values_batch
from irb_drake.analysis.summary import RunSummary, summarize
from irb_drake.compiled import run_in_blocks
from irb_drake.control import layout
from irb_drake.io.cases import Case, step_count
from irb_drake.io.log_signals import LOGGED_SIGNALS
from irb_drake.io.parameters import IKParameters
from irb_drake.loop.closed_loop import RunInputs, RunLogs, arm_jacobians, simulate_runs
from irb_drake.loop.telemetry import cycle_columns, named_signals
from irb_drake.model.arm import Arm, compiled_arm
from irb_drake.model.kinematics import IRB2000_KINEMATICS, ClosedFormKinematics
from irb_drake.model.robot import CONTROL_PERIOD_S

#: The kernel's logs each signal needs (the others are kept one sample deep and overwritten).
_NEEDS = {
    "q": ("q",),
    "qdot": ("applied",),
    "speed_saturated": ("saturated",),
    "range_clamped": ("clamped",),
    "sigma_estimates": ("est",),
    "p_desired": ("p_d",),
    "singular_values": ("q", "out"),
    "jacobian_singular_values": ("q",),
}


@dataclass
class BatchResult:
    cases: list[Case]
    logs: dict[str, np.ndarray]  # name -> (runs, samples, ...)

    def run_logs(self, i: int) -> dict[str, np.ndarray]:
        """The logs of run ``i``, as :func:`irb_drake.sim.simulation.simulate` returns them."""
        return {name: data[i] if name != "t" else data for name, data in self.logs.items()}

    def summaries(self, period_s: float = CONTROL_PERIOD_S) -> list[RunSummary]:
        """:func:`irb_drake.analysis.summary.summarize` of every run (needs every signal recorded)."""
        return [summarize(case, self.run_logs(i), period_s=period_s) for i, case in enumerate(self.cases)]


def simulate_batch(
    cases: Iterable[Case],
    *,
    record: Iterable[str] | None = None,
    period_s: float = CONTROL_PERIOD_S,
    model=IRB2000_KINEMATICS,
    parameters: IKParameters | None = None,
) -> BatchResult:
    """Simulate cases that last the same number of control periods, all at once, on the arm of ``model``.

    ``model`` is a compiled arm (:func:`compiled_arm`): the IRb 2000's closed form, or the
    :class:`~irb_drake.model.plant_kinematics.PlantKinematics` of the cases' ``[robot]`` table
    (:func:`irb_drake.sim.simulation.case_model`) with a serial chain.  ``record`` names the signals
    to keep (default: all of :data:`irb_drake.io.log_signals.LOGGED_SIGNALS`); leaving out the
    monitor's singular values saves a full SVD per run and sample.  ``parameters``, when given,
    replace every case's own controller parameters.
    """
    cases = list(cases)
    arm, steps, record = _checked_batch(cases, model, record, period_s)
    runs, n = len(cases), model.num_joints
    if parameters is None:
        settings = np.array([c.ik.cycle_settings(model.wrist_joints) for c in cases])
    else:
        settings = np.tile(parameters.cycle_settings(model.wrist_joints), (runs, 1))
    out = _BatchLogs(runs, steps + 1, n, record)
    per_run = _per_run_arrays(cases, n)

    def block(start: int, stop: int) -> None:  # runs start..stop-1, in views and a work space of their own
        q0, dp, duration, blend, servo_settings, servo_size = (x[start:stop] for x in per_run)
        inputs = RunInputs(q0, dp, duration, blend, servo_settings, servo_size, steps, float(period_s))
        simulate_runs(inputs, out.run_logs(start, stop), arm, settings[start:stop])

    run_in_blocks(runs, block)
    logs = {"t": np.arange(steps + 1) * period_s}
    logs.update(
        named_signals(
            record,
            n,
            period_s,
            cycle=out.cycle,
            sigma_estimates=out.est,
            q=out.q,
            applied=out.applied,
            speed_saturated=out.saturated,
            range_clamped=out.clamped,
            p_desired=out.p_d,
            monitor=lambda q, w, d: monitor_values_batch(arm_jacobians(arm, q), w, d),
        )
    )
    return BatchResult(cases, logs)


class _BatchLogs:
    """The kernel's logs of a batch, (runs, samples, size): a log that no recorded signal reads keeps one sample a
    run (the last), and of the cycle's result vector only the columns the recorded signals read are kept."""

    def __init__(self, runs: int, samples: int, n: int, record: tuple[str, ...]):
        kept = {log for name in record for log in _NEEDS.get(name, ("out",))}

        def log(name: str, size: int, dtype=float) -> np.ndarray:
            return np.empty((runs, samples if name in kept else 1, size), dtype=dtype)

        self.q, self.p_d, self.est = log("q", n), log("p_d", 3), log("est", 2)
        self.columns = np.asarray(cycle_columns(record, n), dtype=np.int64)  # the same for every run
        self.out = log("out", len(self.columns))
        self.position = np.full(layout.result_size(n), -1)
        self.position[self.columns] = np.arange(len(self.columns))
        self.applied, self.saturated, self.clamped = (
            log("applied", n),
            log("saturated", n, np.bool_),
            log("clamped", n, np.bool_),
        )

    def cycle(self, part: slice) -> np.ndarray:
        """The kept columns of a field of the cycle's result (``part``, its slice of the whole vector)."""
        return self.out[..., self.position[part]]

    def run_logs(self, start: int, stop: int) -> RunLogs:
        """The kernel's record of the logs of runs ``start`` to ``stop - 1``: views of these arrays."""
        return RunLogs(
            self.q[start:stop],
            self.p_d[start:stop],
            self.columns,
            self.out[start:stop],
            self.est[start:stop],
            self.applied[start:stop],
            self.saturated[start:stop].view(np.uint8),
            self.clamped[start:stop].view(np.uint8),
        )


def _checked_batch(cases: list[Case], model, record, period_s: float) -> tuple[Arm, int, tuple[str, ...]]:
    """The compiled arm of ``model``, the number of periods every case lasts and the signals to record, or a
    ValueError saying why the batch cannot run."""
    arm = compiled_arm(model)
    if arm is None:
        reason = getattr(model, "kinematics_source", "it is neither the closed form nor a serial chain")
        raise ValueError(f"the batch engine runs compiled arms only; {model.name}: {reason}")
    if any(c.robot is not None for c in cases) and isinstance(model, ClosedFormKinematics):
        raise ValueError("[robot] cases need model=, their arm's model (irb_drake.sim.simulation.case_model)")
    counts = {step_count(c.duration, period_s) for c in cases}
    if len(counts) != 1:
        raise ValueError(f"cases in one batch must last the same number of periods, got {sorted(counts)}")
    record = tuple(LOGGED_SIGNALS) if record is None else tuple(record)
    unknown = set(record) - set(LOGGED_SIGNALS)
    if unknown:
        raise ValueError(f"unknown signals {sorted(unknown)}")
    return arm, counts.pop(), record


def _per_run_arrays(cases: list[Case], n: int) -> tuple[np.ndarray, ...]:
    """What :class:`~irb_drake.loop.closed_loop.RunInputs` holds, a row a case: q0, dp, duration, blend, the
    servo's settings and its state's size."""
    return (
        np.array([c.q0 for c in cases]),
        np.array([c.dp for c in cases]),
        np.array([c.duration for c in cases]),
        np.array([c.blend for c in cases]),
        np.array([c.servo.settings() for c in cases]),
        np.array([c.servo.state_size(n) for c in cases], dtype=np.int64),
    )
