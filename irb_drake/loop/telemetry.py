"""Telemetry: what a case run logs, as one vector per system, and the named signals in those vectors.

One ``telemetry`` port per system, stacked by a C++ ``Multiplexer`` into one ``VectorLogSink``: a step of the
Simulator evaluates a handful of Python ports, not one per signal.  The vectors' contents are in
``docs/architecture.md`` ("Telemetry"); :func:`named_signals` turns them, or the batch engine's arrays, into the
signals of :data:`irb_drake.io.log_signals.LOGGED_SIGNALS`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable

import numpy as np

from irb_drake.analysis.singular_values import monitor_values_of_run
from irb_drake.control import layout
from irb_drake.io.log_signals import LOGGED_SIGNALS, log_array

#: The signals of ``LOGGED_SIGNALS`` that a case run computes after the run from its logs (the monitor's),
#: rather than in a system of the Diagram at every step.
AFTER_THE_RUN = ("singular_values", "jacobian_singular_values")


def controller_size(n: int) -> int:
    """Length of the controller's telemetry vector."""
    return layout.result_size(n) + layout.estimate_size(n)


def servo_size(n: int, state_size: int = 0) -> int:
    """Length of the servo's telemetry vector, for a servo model with ``state_size`` values of state beyond
    ``q`` (:meth:`irb_drake.io.servo_spec.ServoSpec.state_size`)."""
    return 4 * n + state_size


def servo_slices(n: int) -> dict[str, slice]:
    """Where each part lies in the servo's telemetry vector: ``q``, ``applied`` (the increment), the two
    limit flags, and the servo model's own ``state`` (to the end); ``flags`` spans the two flags, in this order."""
    return {
        "q": slice(0, n),
        "applied": slice(n, 2 * n),
        "speed_saturated": slice(2 * n, 3 * n),
        "range_clamped": slice(3 * n, 4 * n),
        "flags": slice(2 * n, 4 * n),
        "state": slice(4 * n, None),
    }


def source_slices() -> dict[str, slice]:
    """Where the trajectory source's desired position [m] and velocity [m/s; rad/s] lie in its telemetry, in
    this order, to the end."""
    return {"desired_position": slice(0, 3), "desired_velocity": slice(3, 9)}


def monitor_size(n: int) -> int:
    """Length of the monitor's telemetry vector."""
    return 2 * layout.solve_size(n)


def split(logged: np.ndarray, sizes: dict[str, int]) -> dict[str, np.ndarray]:
    """The telemetry vectors of the stacked ones ``logged`` (samples, sum of ``sizes``, in their order)."""
    parts, start = {}, 0
    for key, size in sizes.items():
        parts[key] = logged[:, start : start + size]
        start += size
    return parts


ArrayOrMaker = np.ndarray | Callable[[], np.ndarray]


def cycle_slices(n: int) -> dict[str, slice]:
    """Where each signal that comes from the cycle's result vector lies in it: every field of
    :data:`~irb_drake.control.layout.RESULT_FIELDS` under its own name (the monitor's inputs ``w`` and ``d`` of
    ``singular_values`` among them), ``qdot_command`` (the increments, divided by T when logged) and the two
    halves of the pose error."""
    slices = layout.result_slices(n)
    error = slices["pose_error"]
    return {
        **slices,
        "qdot_command": slices["joint_increments"],
        "translation_error": slice(error.start, error.start + 3),
        "orientation_error": slice(error.start + 3, error.stop),
    }


def cycle_columns(record: Iterable[str], n: int) -> np.ndarray:
    """The columns of the cycle's output vector that the signals ``record`` need, ascending."""
    slices = cycle_slices(n)
    names = set(record)
    if "singular_values" in names:  # the monitor weights J by the cycle's own w and d
        names |= {"wrist_weight", "weighting_direction"}
    columns = {c for name in names if name in slices for c in range(slices[name].start, slices[name].stop)}
    return np.array(sorted(columns), dtype=np.int64)


def named_signals(
    record: Iterable[str],
    n: int,
    period_s: float,
    *,
    cycle: Callable[[slice], np.ndarray],
    sigma_estimates: np.ndarray,
    q: np.ndarray,
    applied: np.ndarray,
    speed_saturated: np.ndarray,
    range_clamped: np.ndarray,
    p_desired: np.ndarray,
    monitor: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
) -> dict[str, np.ndarray]:
    """The signals ``record`` (names of ``LOGGED_SIGNALS``) in their stored form (:func:`log_array`).

    Every piece has the components on its last axis and any leading (run, sample) axes:
    ``cycle(s)`` gives the part ``s`` of the cycle's output vector (:func:`cycle_slices`),
    ``sigma_estimates`` (..., 2), ``q``, ``applied``, ``speed_saturated``, ``range_clamped`` (..., n),
    ``p_desired`` (..., 3).  ``monitor(q, w, d)`` gives the singular values of ``W J`` then of ``J``
    (..., 2 m) at the logged ``q``, ``w`` (...) and ``d`` (..., 6): the signals of :data:`AFTER_THE_RUN`,
    called once, and only when one of them is recorded.
    """
    slices = cycle_slices(n)
    m = layout.solve_size(n)
    after = functools.cache(  # the two signals share one pass
        lambda: monitor(q, cycle(slices["wrist_weight"])[..., 0], cycle(slices["weighting_direction"]))
    )
    pieces: dict[str, ArrayOrMaker] = {
        "q": q,
        "qdot": lambda: applied / period_s,
        "speed_saturated": speed_saturated,
        "range_clamped": range_clamped,
        "qdot_command": lambda: cycle(slices["qdot_command"]) / period_s,
        "sigma_estimates": sigma_estimates,
        "p_desired": p_desired,
        "singular_values": lambda: after()[..., :m],
        "jacobian_singular_values": lambda: after()[..., m:],
    }
    signals = {}
    for name in record:
        piece = pieces.get(name, lambda name=name: cycle(slices[name]))
        signals[name] = log_array(name, np.ascontiguousarray(piece() if callable(piece) else piece))
    return signals


def diagram_signals(telemetry: dict[str, np.ndarray], n: int, period_s: float, model) -> dict[str, np.ndarray]:
    """Every signal of ``LOGGED_SIGNALS`` from the logged telemetry vectors (samples, components), keyed
    ``source``, ``controller``, ``servo``; those of :data:`AFTER_THE_RUN` from the Jacobians of ``model`` at
    the logged ``q``."""
    controller, servo = telemetry["controller"], telemetry["servo"]
    size, at = layout.result_size(n), servo_slices(n)
    estimate = layout.estimate_slices(n)
    return named_signals(
        LOGGED_SIGNALS,
        n,
        period_s,
        cycle=lambda part: controller[:, part],
        sigma_estimates=controller[:, size + estimate["sigma5"].start : size + estimate["sigma6"].stop],
        q=servo[:, at["q"]],
        applied=servo[:, at["applied"]],
        speed_saturated=servo[:, at["speed_saturated"]],
        range_clamped=servo[:, at["range_clamped"]],
        p_desired=telemetry["source"][:, source_slices()["desired_position"]],
        monitor=lambda q, w, d: monitor_values_of_run(model, q, w, d),
    )
