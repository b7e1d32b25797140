"""Floating-point operations of one control cycle, counted by running the cycle's own code on counting numbers.

How: in a fresh interpreter with ``IRB_DRAKE_UNCOMPILED=1`` (:mod:`irb_drake.compiled`) the
compiled modules run from their ``.py`` sources, as plain Python.  The cycle of the closed loop
(:func:`irb_drake.loop.closed_loop.compiled_cycle` of the closed-form IRb 2000: the
kinematics, the DLS solve, the estimates, the rest of the law) runs on arrays
of :class:`Counted` numbers, and every ``+ - * /`` and square root is counted
(comparisons, ``abs`` and sign changes are not; sines and cosines are
counted apart).  Each operation is booked to the part of the cycle whose
function is on the call stack:

* ``kinematics``: :func:`irb_drake.model.kinematics.closed_form_kinematics`, pose and Jacobian;
* ``dls_solve``: :mod:`irb_drake.control.linalg` called by the cycle (eqs. 28-30);
* ``sigma6`` and ``sigma5``: :func:`irb_drake.control.estimator.estimate_step`, the sigma5 part being its
  ``if track_sigma5:`` block (with the solve it calls);
* ``other``: the rest (weighting, damping, feedback, limits, the fault gate).

Counted as the paper counts (Section IV): a sum written ``s = 0.0; s += a * b``
adds to an exact zero first, where the paper's count of an inner product of n
terms is n products and n - 1 additions, and the estimates take the square
roots of ``sigma_hat^2``, which the paper does not (it computes the squares,
eq. 12).  Both are tallied apart, per part (``accumulator_starts`` and
``estimate_square_roots``), and :func:`count_cycle_flops` gives the count
without them beside ours.

``python -m irb_drake.bench.flop_count`` prints the counts of every
cycle of Trajectory 1 (weighted DLS), as JSON.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

from irb_drake.compiled import UNCOMPILED_SWITCH, is_compiled

PARTS = ("kinematics", "dls_solve", "sigma6", "sigma5", "other")
#: The paper's counts per cycle (Section IV), in the order of PARTS without "other".
PAPER_FLOPS = {"kinematics": 127, "dls_solve": 466, "sigma6": 92, "sigma5": 115}
COUNT_CASE = "traj1-wdls"


class _Tally:
    def __init__(self):
        self.flops = dict.fromkeys(PARTS, 0)
        self.trig = dict.fromkeys(PARTS, 0)
        self.starts = dict.fromkeys(PARTS, 0)
        self.roots = dict.fromkeys(PARTS, 0)
        self.sigma5_lines: tuple[int, int] = (0, 0)
        #: Where the estimates take sigma_hat = sqrt(sigma_hat^2): the function's name and the line.
        self.sigma_root: tuple[str, int] = ("", 0)

    def part(self) -> str:
        frame = sys._getframe(2)
        found = "other"
        while frame is not None:
            name = frame.f_code.co_name
            if name == "estimate_step":
                lo, hi = self.sigma5_lines
                return "sigma5" if lo <= frame.f_lineno < hi else "sigma6"
            if name == "closed_form_kinematics":
                return "kinematics"
            if name in ("normal_equations", "cholesky_upper", "cholesky_solve"):
                found = "dls_solve"
            frame = frame.f_back
        return found


TALLY = _Tally()


class Counted:
    """A float whose arithmetic is counted in :data:`TALLY`."""

    __slots__ = ("v",)
    __array_ufunc__ = None  # numpy defers to the reflected operations below

    def __init__(self, v):
        self.v = float(v.v if isinstance(v, Counted) else v)

    def _op(self, other, f):
        TALLY.flops[TALLY.part()] += 1
        return Counted(f(self.v, other.v if isinstance(other, Counted) else float(other)))

    def __add__(self, o):
        return self._op(o, lambda a, b: a + b)

    def __radd__(self, o):
        if o == 0:  # a plain zero on the left: a sum's start, ``s = 0.0; s += ...`` in the source
            TALLY.starts[TALLY.part()] += 1
        return self._op(o, lambda a, b: b + a)

    def __sub__(self, o):
        return self._op(o, lambda a, b: a - b)

    def __rsub__(self, o):
        return self._op(o, lambda a, b: b - a)

    def __mul__(self, o):
        return self._op(o, lambda a, b: a * b)

    def __rmul__(self, o):
        return self._op(o, lambda a, b: b * a)

    def __truediv__(self, o):
        return self._op(o, lambda a, b: a / b)

    def __rtruediv__(self, o):
        return self._op(o, lambda a, b: b / a)

    def __pow__(self, exponent):
        if not (isinstance(exponent, int) and exponent >= 1):
            raise TypeError(f"only whole powers are counted, got {exponent!r}")
        TALLY.flops[TALLY.part()] += exponent - 1  # x**k as k - 1 multiplications
        return Counted(self.v**exponent)

    def __neg__(self):
        return Counted(-self.v)

    def __abs__(self):
        return Counted(abs(self.v))

    def __float__(self):
        return self.v

    def __int__(self):
        return int(self.v)

    def __index__(self):
        return int(self.v)

    def __bool__(self):
        return bool(self.v)

    def _value(self, o):
        return o.v if isinstance(o, Counted) else float(o)

    def __lt__(self, o):
        return self.v < self._value(o)

    def __le__(self, o):
        return self.v <= self._value(o)

    def __gt__(self, o):
        return self.v > self._value(o)

    def __ge__(self, o):
        return self.v >= self._value(o)

    def __eq__(self, o):
        return self.v == self._value(o)

    def __hash__(self):
        return hash(self.v)


class _CountingMath:
    """The ``math`` functions the law uses, counting square roots as flops and sines and cosines apart."""

    import math as _m

    pi = _m.pi

    def _call(self, tally: dict, function, x):
        tally[TALLY.part()] += 1
        return Counted(function(float(x)))

    def sqrt(self, x):
        caller = sys._getframe(1)
        if (caller.f_code.co_name, caller.f_lineno) == TALLY.sigma_root:  # sigma_hat from sigma_hat^2 (eq. 12)
            TALLY.roots[TALLY.part()] += 1
        return self._call(TALLY.flops, self._m.sqrt, x)

    def sin(self, x):
        return self._call(TALLY.trig, self._m.sin, x)

    def cos(self, x):
        return self._call(TALLY.trig, self._m.cos, x)

    def exp(self, x):
        return self._call(TALLY.trig, self._m.exp, x)

    def copysign(self, a, b):
        return Counted(self._m.copysign(float(a), float(b)))

    def isfinite(self, x):
        return self._m.isfinite(float(x))

    def isnan(self, x):
        return self._m.isnan(float(x))


class _CountingCython:
    """Cython's pure-Python shadow, but the C arrays a function declares are lists, which keep
    :class:`Counted` numbers as they are (the shadow's arrays convert them to ``float``)."""

    import cython as _cython

    @staticmethod
    def declare(kind, *value):
        return value[0] if value else [0.0] * 64

    def __getattr__(self, name):
        return getattr(self._cython, name)


class _CountingNumpy:
    """numpy, but new arrays hold :class:`Counted` numbers."""

    def __getattr__(self, name):
        return getattr(np, name)

    @staticmethod
    def empty(shape, dtype=float):
        if dtype is not float:
            return np.empty(shape, dtype=dtype)
        out = np.empty(shape, dtype=object)
        out.fill(Counted(0.0))
        return out

    zeros = empty

    @staticmethod
    def empty_like(a):
        return _CountingNumpy.empty(np.shape(a))


def counted(a) -> np.ndarray:
    """An object array of :class:`Counted` with the values of ``a``."""
    a = np.asarray(a, dtype=float)
    out = np.empty(a.shape, dtype=object)
    for index in np.ndindex(a.shape):
        out[index] = Counted(a[index])
    return out


def _count_in_this_process() -> dict:
    import irb_drake.control.cycle as cycle
    import irb_drake.loop.closed_loop as closed_loop
    from irb_drake.control import layout
    from irb_drake.control.cycle import start_estimate
    from irb_drake.io.cases import BUILTIN_CASES
    from irb_drake.loop.batch import simulate_batch
    from irb_drake.model.kinematics import IRB2000_KINEMATICS as model
    from irb_drake.model.robot import CONTROL_PERIOD_S
    from irb_drake.motion.blended_line import desired_motion

    if is_compiled(cycle):
        raise RuntimeError(f"run with {UNCOMPILED_SWITCH}=1: the count needs the law as plain Python")
    case = BUILTIN_CASES[COUNT_CASE]
    logs = simulate_batch([case]).run_logs(0)  # the run's own samples, to count each of its cycles (before
    # the modules are patched below)
    start_pose = model.pose_and_jacobian(np.array(case.q0))
    estimates = [start_estimate(np.array(case.q0), case.ik.cycle_settings(model.wrist_joints), model)]
    _count_in_the_law()
    settings = counted(case.ik.cycle_settings(model.wrist_joints))
    arm = _counted_arm(model)
    per_cycle = []
    for k in range(len(logs["t"])):
        p_d, v_d = desired_motion(k * CONTROL_PERIOD_S, start_pose[0], case.dp, case.duration, case.blend)
        for part in PARTS:
            TALLY.flops[part] = TALLY.trig[part] = TALLY.starts[part] = TALLY.roots[part] = 0
        est_out, out = _CountingNumpy.empty(layout.estimate_size(6)), _CountingNumpy.empty(layout.result_size(6))
        closed_loop.compiled_cycle(
            counted(logs["q"][k]),
            counted(p_d),
            counted(start_pose[1]),
            counted(v_d),
            counted(estimates[-1]),
            settings,
            arm,
            CONTROL_PERIOD_S,
            est_out,
            out,
            _CountingNumpy.empty(layout.work_shape(6)),
        )
        estimates.append(np.array([float(x) for x in est_out]))
        per_cycle.append(
            {
                "flops": dict(TALLY.flops),
                "trig": dict(TALLY.trig),
                "starts": dict(TALLY.starts),
                "roots": dict(TALLY.roots),
            }
        )
    return {"case": COUNT_CASE, "cycles": per_cycle}


def _count_in_the_law() -> None:
    """Make the uncompiled law count what it computes, in this process: its modules' numpy, the C library's
    functions they cimport, the settings' numbers and the kinematics' literal zeros; and find the source lines
    that book an operation to sigma5 and to the estimates' square roots."""
    import inspect

    import irb_drake.control.cycle as cycle
    import irb_drake.control.damping as damping
    import irb_drake.control.estimator as estimator
    import irb_drake.control.faults as faults
    import irb_drake.control.feedback as feedback
    import irb_drake.control.linalg as linalg
    import irb_drake.control.saturation as saturation
    import irb_drake.control.weighting as weighting
    import irb_drake.loop.closed_loop as closed_loop
    import irb_drake.model.kinematics as kinematics
    from irb_drake.control import layout as settings_layout

    counting_math = _CountingMath()
    kinematics.cython = _CountingCython()
    record_of = settings_layout.settings_record

    def counted_record(vector):  # the settings' numbers as they come, counted: the law computes with them
        record = record_of(vector)
        for i, (name, kind, _) in enumerate(settings_layout.CYCLE_SETTINGS):
            if kind == "double":
                setattr(record, name, vector[i])
        return record

    settings_layout.settings_record = counted_record
    for module in (cycle, damping, estimator, faults, feedback, linalg, saturation, weighting, closed_loop, kinematics):
        module.np = _CountingNumpy()
        for name in ("sqrt", "sin", "cos", "exp", "copysign", "isfinite", "isnan"):  # the C library's, cimported
            if hasattr(module, name):
                setattr(module, name, getattr(counting_math, name))
    kinematics_of = closed_loop.closed_form_kinematics

    def counted_kinematics(q, geometry, p, R, J, p_wc):
        # the kinematics store literal zeros as plain floats, whose products would go uncounted in the law
        kinematics_of(q, geometry, p, R, J, p_wc)
        for a in (p, R, J, p_wc):
            for index in np.ndindex(a.shape):
                a[index] = Counted(a[index])

    closed_loop.closed_form_kinematics = counted_kinematics
    source, first = inspect.getsourcelines(estimator.estimate_step)
    start = next(i for i, line in enumerate(source) if "if track_sigma5:" in line)
    end = next(i for i, line in enumerate(source) if "est_out[L.SIGMA5] = " in line)
    TALLY.sigma5_lines = (first + start, first + end)
    source, first = inspect.getsourcelines(estimator._normalised)
    TALLY.sigma_root = ("_normalised", first + next(i for i, line in enumerate(source) if "return sqrt(" in line))


def _counted_arm(model):
    """The compiled arm of ``model``, uncompiled: a Python object, whose arrays are made of counted numbers."""
    from irb_drake.model.arm import compiled_arm

    arm = compiled_arm(model)
    arm.geometry = counted(model.geometry)
    arm.limits.lower_rad, arm.limits.upper_rad, arm.limits.speed_rad_s = (
        counted(x) for x in (model.lower_limits_rad, model.upper_limits_rad, model.speed_limits_rad_s)
    )
    return arm


def count_cycle_flops() -> dict:
    """Run the count in a fresh interpreter (the law uncompiled) and summarise it per part: median and range."""
    env = dict(os.environ, **{UNCOMPILED_SWITCH: "1"})
    done = subprocess.run(
        [sys.executable, "-m", "irb_drake.bench.flop_count"], env=env, capture_output=True, text=True, check=False
    )
    if done.returncode != 0:
        raise RuntimeError(f"the flop count failed: {(done.stderr.strip().splitlines() or ['no message'])[-1]}")
    cycles = json.loads(done.stdout)["cycles"]
    summary: dict = {}
    for part in PARTS:
        counts = np.array([c["flops"][part] for c in cycles])
        summary[part] = int(np.median(counts))
        summary[f"{part}_range"] = [int(counts.min()), int(counts.max())]
    summary["accumulator_starts"] = {p: int(np.median([c["starts"][p] for c in cycles])) for p in PARTS}
    summary["estimate_square_roots"] = {p: int(np.median([c["roots"][p] for c in cycles])) for p in PARTS}
    summary["as_the_paper_counts"] = {
        p: int(np.median([c["flops"][p] - c["starts"][p] - c["roots"][p] for c in cycles])) for p in PARTS
    }
    totals = np.array([sum(c["flops"].values()) for c in cycles])
    summary["total"] = int(np.median(totals))
    summary["total_range"] = [int(totals.min()), int(totals.max())]
    summary["trig_calls"] = int(np.median([sum(c["trig"].values()) for c in cycles]))
    summary["cycles_counted"] = len(cycles)
    summary["case"] = COUNT_CASE
    summary["method"] = f"instrumented run of the same code, {UNCOMPILED_SWITCH}=1, + - * / and sqrt counted"
    return summary


if __name__ == "__main__":
    print(json.dumps(_count_in_this_process()))
