"""Compile the Numba code once per machine, and say so while it happens.

The control law, the kinematics, the desired path, the saturation and the batch
engine are ``numba.njit(cache=True)`` functions: compiled at their first call
and cached on disk (Numba's cache, beside the modules or in ``NUMBA_CACHE_DIR``).
:func:`ensure_compiled` calls each entry point once with small inputs, under
one notice on standard error when that takes long (a cold cache), so that no
later call stalls.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TextIO

import numpy as np

#: A warm-up that takes longer than this [s] is compiling: it is announced.  Loading the cached code took up to
#: 2.7 s on a 2-core machine busy with other work, compiling it takes 10 s and more.
COMPILE_NOTICE_AFTER_S = 5.0


@contextmanager
def compile_notice(what: str, stream: TextIO | None = None, after_s: float = COMPILE_NOTICE_AFTER_S) -> Iterator[None]:
    """Say on one line of ``stream`` (standard error) that ``what`` is compiling, and how long it took.

    Nothing is printed when the block ends within ``after_s`` (the compiled code came from the disk cache).
    """
    stream = stream or sys.stderr
    start = time.perf_counter()
    printed = threading.Event()

    def announce() -> None:
        stream.write(f"numba: compiling {what} (once; cached on disk for later runs) ...")
        stream.flush()
        printed.set()

    timer = threading.Timer(after_s, announce)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        timer.join()
        if printed.is_set():
            stream.write(f" done in {time.perf_counter() - start:.1f} s\n")
            stream.flush()


def _warm_up_systems() -> None:
    """Call what the LeafSystems call, as they call it (the same argument types)."""
    from irb_drake.analysis.singular_values import monitor_values
    from irb_drake.control.cycle import ik_cycle, start_estimate
    from irb_drake.control.saturation import saturate_increments
    from irb_drake.control.servo import initial_servo_state, servo_step
    from irb_drake.control.weighting import wrist_weight
    from irb_drake.io.parameters import IKParameters
    from irb_drake.io.servo_spec import IDEAL_SERVO
    from irb_drake.loop.closed_loop import telemetry_cycle
    from irb_drake.loop.telemetry import controller_size
    from irb_drake.model.kinematics import IRB2000_KINEMATICS as model
    from irb_drake.model.kinematics import kinematics
    from irb_drake.motion.blended_line import desired_motion_at

    q = np.array([0.0, 0.2, -1.5, 0.0, 0.1, 0.0])
    k = kinematics(q)
    settings = IKParameters().cycle_settings()
    est = start_estimate(q, settings, model)
    ik_cycle(q, k.p_m, k.R, np.zeros(6), est, settings, model, 0.012)

    telemetry_cycle(settings, model, 0.012)(q, k.p_m, k.R, np.zeros(6), est, np.empty(controller_size(6)))
    n = model.num_joints
    limits = (model.lower_limits_rad, model.upper_limits_rad, model.speed_limits_rad_s)
    saturate_increments(q, np.zeros(n), 0.012, *limits, np.empty(n), np.empty(n, bool), np.empty(n, bool))
    servo_settings, servo_state = IDEAL_SERVO.settings(), np.empty(IDEAL_SERVO.state_size(n))
    initial_servo_state(q, servo_settings, servo_state)
    servo_step(
        q, np.zeros(n), servo_settings, servo_state, 0.012, *limits, np.empty(n), np.empty(n, bool), np.empty(n, bool)
    )
    desired_motion_at(0.0, k.p_m, np.zeros(3), 1.0, 0.1, np.empty(3), np.empty(6))
    wrist_weight(0.01, 0.04, 0.1)
    monitor_values(k.J.copy(), 0.5, np.zeros(6), np.empty(12))


def _warm_up_batch() -> None:
    """Run the batch engine once, with the monitor's signals; and the batch weighting the study's metrics use."""
    from irb_drake.control.weighting import weighted_jacobians
    from irb_drake.io.cases import BUILTIN_CASES
    from irb_drake.loop.closed_loop import simulate_batch
    from irb_drake.model.kinematics import kinematics

    case = BUILTIN_CASES["traj1-dls"].replace(dp=(0.0, 0.0, 0.0), duration=0.024, blend=0.006)
    logs = simulate_batch([case], record=("q", "wrist_weight", "singular_values")).logs
    weighted_jacobians(kinematics(logs["q"]).J, logs["wrist_weight"])  # as irb_drake.studies.monte_carlo.metrics


_compiled: set[str] = set()
_PARTS = {"the control law": _warm_up_systems, "the batch engine": _warm_up_batch}


def ensure_compiled(part: str = "the control law") -> None:
    """Compile (or load from the cache) the Numba code of ``part`` (see :data:`_PARTS`), once per process."""
    if part in _compiled:
        return
    _compiled.add(part)  # before the warm-up: the batch engine's warm-up runs the batch engine
    with compile_notice(part):
        _PARTS[part]()
