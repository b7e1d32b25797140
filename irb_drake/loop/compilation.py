"""Compile the Numba code once per machine, and say so while it happens.

The control law, the kinematics, the desired path, the saturation and the batch
engine are ``numba.njit(cache=True)`` functions: compiled at their first call
and cached on disk (Numba's cache, beside the modules or in ``NUMBA_CACHE_DIR``).
:func:`ensure_compiled` calls each entry point once with small inputs, under
one notice on standard error when that takes long (a cold cache), so that no
later call stalls.  On a cold cache a second process compiles a share of the same
functions into the same cache meanwhile (:func:`compiling_alongside`): Numba
compiles one function at a time per process, and the machine has more than one core.
"""

from __future__ import annotations

import functools
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TextIO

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


def _system_steps() -> list[tuple[str, Callable[[], object]]]:
    """The control law's warm-up, in order: what the LeafSystems call, as they call it (the same argument types).

    The law comes first, then what it does not call: the second process's share (:func:`_alongside_systems`)
    takes the steps after ``"any arm"`` from here.  Any pose, Jacobian and estimate give the law its
    argument types.
    """
    from irb_drake.analysis.singular_values import monitor_values
    from irb_drake.control.cycle import dls_cycle, ik_cycle, start_estimate
    from irb_drake.control.layout import estimate_size, output_size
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
    n = model.num_joints
    settings = IKParameters().cycle_settings()
    limits = (model.lower_limits_rad, model.upper_limits_rad, model.speed_limits_rad_s)
    p, R, est = np.zeros(3), np.eye(3), np.ones(estimate_size(n))
    pose = functools.cache(lambda: kinematics(q))  # compiled at the first step that needs it
    servo_settings, servo_state = IDEAL_SERVO.settings(), np.empty(IDEAL_SERVO.state_size(n))

    def flags() -> tuple[np.ndarray, np.ndarray]:
        return np.empty(n, bool), np.empty(n, bool)

    return [
        ("law", lambda: dls_cycle(q, p, R, np.eye(6), p, R, np.zeros(6), est, settings, *limits, 0.012,
                                  np.empty(est.size), np.empty(output_size(n)))),
        ("closed form", lambda: telemetry_cycle(settings, model, 0.012)(
            q, pose().p_m, pose().R, np.zeros(6), est, np.empty(controller_size(n)))),
        ("any arm", lambda: ik_cycle(q, pose().p_m, pose().R, np.zeros(6), est, settings, model, 0.012)),
        ("start", lambda: start_estimate(q, settings, model)),
        ("saturation", lambda: saturate_increments(q, np.zeros(n), 0.012, *limits, np.empty(n), *flags())),
        ("servo start", lambda: initial_servo_state(q, servo_settings, servo_state)),
        ("servo", lambda: servo_step(q, np.zeros(n), servo_settings, servo_state, 0.012, *limits, np.empty(n),
                                     *flags())),
        ("motion", lambda: desired_motion_at(0.0, pose().p_m, np.zeros(3), 1.0, 0.1, np.empty(3), np.empty(6))),
        ("weight", lambda: wrist_weight(0.01, 0.04, 0.1)),
        ("monitor", lambda: monitor_values(pose().J.copy(), 0.5, np.zeros(6), np.empty(2 * n))),
    ]  # fmt: skip


def _warm_up_systems() -> None:
    """Run :func:`_system_steps`, in order."""
    for _, step in _system_steps():
        step()


def _alongside_systems() -> None:
    """The second process's share of :func:`_warm_up_systems` on a cold cache (:func:`compiling_alongside`).

    The leaves of :func:`~irb_drake.control.cycle.dls_cycle` in the reverse of the order in which compiling
    the law reaches them (the warm-up compiles the law first); then, while the warm-up compiles the law itself
    and the closed form around it, the closed-form kinematics and the warm-up's own steps after the law's.  Each
    leaf with the argument types the law gives it, so that each lands in the cache as the overload the
    warm-up will look for (``tests/test_control_law.py`` checks that it compiles nothing else).
    """
    from irb_drake.control.damping import damping_squared
    from irb_drake.control.estimator import estimate_from_svd, estimate_step
    from irb_drake.control.faults import input_fault
    from irb_drake.control.feedback import feedback_shaping, pose_error
    from irb_drake.control.linalg import cholesky_upper, damped_solution, damped_system
    from irb_drake.control.saturation import saturate_increments
    from irb_drake.control.weighting import weight_along, weighting_direction
    from irb_drake.io.parameters import IKParameters
    from irb_drake.model.kinematics import IRB2000_KINEMATICS as model
    from irb_drake.model.kinematics import kinematics

    n = model.num_joints
    q, v, y, p = np.zeros(n), np.ones(6), np.zeros(n), np.zeros(3)
    J, M, G, R = np.eye(n), np.empty((n, n)), np.eye(n), np.eye(3)
    est, fresh = np.ones(2 + 2 * n), np.empty(2 + 2 * n)
    settings = IKParameters(scheme="wdls").cycle_settings()
    limits = (model.lower_limits_rad, model.upper_limits_rad, model.speed_limits_rad_s)
    leaves = (
        lambda: saturate_increments(q, y, 0.012, *limits, np.empty(n), np.empty(n, bool), np.empty(n, bool)),
        lambda: estimate_step(G, est, 0.01, True, fresh),
        lambda: damped_solution(G, y, J, np.empty(n)),
        lambda: cholesky_upper(J, M),
        lambda: damped_system(J, v, 0.01, M, y),
        lambda: weight_along(v / np.sqrt(6.0), 0.5, np.ones(6)),
        lambda: pose_error(p, R, p, R, np.empty(6)),
        lambda: feedback_shaping(0.1, 0.04, True),
        lambda: damping_squared(0.1, 0.04, 0.04, False),
        lambda: input_fault(q, p, R, np.zeros(6), *limits[:2]),
        lambda: estimate_from_svd(J, fresh),
        lambda: weight_along(v / np.sqrt(6.0), 0.5, J.copy()),
        lambda: weighting_direction(J, est, settings, np.empty(6)),
        lambda: kinematics(q),  # the closed form's kinematics, which the warm-up needs after the law
    )
    steps = _system_steps()
    after = [name for name, _ in steps].index("any arm") + 1  # not the law again, which the warm-up compiles
    for step in (*leaves, *(step for _, step in steps[after:])):
        step()


def _warm_up_batch() -> None:
    """Run the batch engine once, with the monitor's signals; and the batch weighting the study's metrics use."""
    from irb_drake.control.weighting import weighted_jacobians
    from irb_drake.io.cases import BUILTIN_CASES
    from irb_drake.loop.closed_loop import simulate_batch
    from irb_drake.model.kinematics import kinematics

    case = BUILTIN_CASES["traj1-dls"].replace(dp=(0.0, 0.0, 0.0), duration=0.024, blend=0.006)
    logs = simulate_batch([case], record=("q", "wrist_weight", "singular_values")).logs
    weighted_jacobians(kinematics(logs["q"]).J, logs["wrist_weight"])  # as irb_drake.montecarlo.metrics


def _cache_is_cold(part: str) -> bool:
    """Whether Numba's disk cache lacks the code of ``part``: no saved overload, for the current source, of
    the warm-up's largest entry points (read from the cache's index files, compiling nothing)."""
    if part != "the control law":
        return False
    from irb_drake.analysis.singular_values import monitor_values
    from irb_drake.control.cycle import dls_cycle
    from irb_drake.control.servo import servo_step
    from irb_drake.loop.closed_loop import compiled_cycle

    entry_points: tuple[Any, ...] = (compiled_cycle, dls_cycle, monitor_values, servo_step)
    try:
        return not all(f._cache._cache_file._load_index() for f in entry_points)
    except Exception:  # Numba's cache internals moved: no second process, the warm-up compiles alone
        return False


def usable_cpus() -> int:
    """How many CPUs this process may run on (its affinity, where the system tells it)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


#: The second process's share of a part's warm-up (see :func:`compiling_alongside`).
_ALONGSIDE = {"the control law": _alongside_systems}


def compile_alongside(part: str) -> None:
    """The second process's work: compile ``part``'s share into the disk cache, then exit."""
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(0))  # unwinds: a cache file half-written is removed
    try:
        _ALONGSIDE[part]()
    except Exception:  # nothing to report: whatever failed here, the warm-up compiles itself and reports
        pass


@contextmanager
def compiling_alongside(part: str) -> Iterator[subprocess.Popen | None]:
    """While the block compiles ``part``, compile its share (:data:`_ALONGSIDE`) in a second process.

    Only on a cold cache (:func:`_cache_is_cold`), with at least two CPUs, and unless the environment sets
    ``IRB_DRAKE_COMPILE_ALONGSIDE=0``.  Numba compiles one function at a time per process; the two
    processes meet in the disk cache, where each finds what the other saved.  The second process writes
    nothing but the cache and is stopped when the block ends.
    """
    helper = None
    wanted = os.environ.get("IRB_DRAKE_COMPILE_ALONGSIDE", "1") != "0" and usable_cpus() > 1
    if part in _ALONGSIDE and wanted and _cache_is_cold(part):
        command = [
            sys.executable,
            "-c",
            f"from irb_drake.loop.compilation import compile_alongside; compile_alongside({part!r})",
        ]
        try:
            helper = subprocess.Popen(
                command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
            )
        except OSError:
            helper = None
    try:
        yield helper
    finally:
        if helper is not None:
            helper.terminate()  # what it has not finished, the warm-up has compiled itself
            try:
                helper.wait(timeout=10.0)
            except subprocess.TimeoutExpired:  # deaf to SIGTERM inside a long LLVM call
                helper.kill()
                helper.wait()


_compiled: set[str] = set()
_PARTS = {"the control law": _warm_up_systems, "the batch engine": _warm_up_batch}


def ensure_compiled(part: str = "the control law") -> None:
    """Compile (or load from the cache) the Numba code of ``part`` (see :data:`_PARTS`), once per process."""
    if part in _compiled:
        return
    _compiled.add(part)  # before the warm-up: the batch engine's warm-up runs the batch engine
    with compile_notice(part), compiling_alongside(part):
        _PARTS[part]()
