"""Random Cartesian line trajectories that pass through a chosen kind of singular configuration.

Each trajectory is drawn as ``docs/study.md`` describes it: a configuration
``q_s`` on the singular set of its kind, inside the joint ranges; a random
straight line through the end-effector position of ``q_s``, held at the
orientation of ``q_s``, so that the exact inverse-kinematics solution of the
line passes through ``q_s`` halfway.  The run starts at the inverse
kinematics of the line's start, on the branch of ``q_s``.  Its duration is
drawn among those that keep the mean joint speeds under half their limits.

Run ``r`` draws from its own generator, ``numpy.random.default_rng([seed, r])``, so a run is a function of
(seed, run index, parameters), whatever the chunk size and the number of workers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irb_drake.control.faults import MAX_LINEAR_SPEED_M_S
from irb_drake.io.cases import Case
from irb_drake.io.parameters import IKParameters
from irb_drake.model.kinematics import geometry_of
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000
from irb_drake.montecarlo.singular_lines import (
    KIND_BITS,
    LINE_BLEND,
    LINE_DP,
    LINE_DURATION,
    LINE_END_REACHABLE,
    LINE_Q_SINGULAR,
    LINE_SIZE,
    LINE_START,
    first_feasible_line,
    line_timing_index,
)

#: What each trajectory passes through.  ``reach``: joint 3 at its upper range limit, the arm as
#: stretched as its range allows (the elbow's kinematic singularity lies outside the range,
#: :func:`irb_drake.model.kinematics.elbow_singular_q3`), with the line leaving the reachable set.
SINGULARITY_KINDS = ("wrist", "shoulder", "reach", "wrist+shoulder", "wrist+reach", "shoulder+reach")
#: Half the length of the line, drawn uniformly [m].
HALF_LENGTH_M = (0.05, 0.25)
#: Durations on a grid of 20 control periods, so that a chunk simulates in a few batches [s].
DURATION_GRID_S = tuple(round(20 * k * CONTROL_PERIOD_S, 6) for k in range(4, 9))
#: Blend time as a fraction of the duration.
BLEND_FRACTION = 0.2
#: Distance kept from the joint ranges by the singular and start configurations [rad].
RANGE_MARGIN_RAD = 0.05
#: Largest mean joint speed of the exact solution, as a fraction of each joint's limit.
MEAN_SPEED_FRACTION = 0.5
#: Largest joint-space distance from the start to ``q_s`` (one branch of the inverse kinematics) [rad].
MAX_BRANCH_DISTANCE_RAD = 1.5
#: Draws tried for one trajectory before the kind is declared infeasible.
MAX_ATTEMPTS = 1000
#: Draws made at once, and tried in turn by the compiled search.
ATTEMPTS_PER_BLOCK = 8

_GRID_S = np.array(DURATION_GRID_S)
_GEOMETRY = geometry_of(IRB2000)


@dataclass(frozen=True)
class StudyTrajectory:
    """One drawn run: its case (with the study's parameters) and how it was made."""

    run: int
    """Global run index: chunk * chunk size + position in the chunk."""
    kind: str
    case: Case
    q_singular_rad: np.ndarray
    """The singular configuration the exact solution passes through, halfway."""
    target_reachable: bool
    """The line's end pose has an inverse-kinematics solution within the joint ranges."""


def line_timing(
    order: np.ndarray, travel_rad: np.ndarray, dp_m: np.ndarray, speed_limits_rad_s: np.ndarray
) -> tuple[float, float] | None:
    """The first duration of :data:`DURATION_GRID_S`, in the drawn ``order``, that keeps the mean joint speeds of
    ``travel_rad`` under :data:`MEAN_SPEED_FRACTION` of the limits and the line ``dp_m``'s cruise speed under the
    fault gate's; with its blend: ``(duration_s, blend_s)``, or None where none does
    (:func:`~irb_drake.montecarlo.singular_lines.line_timing_index`)."""
    i = line_timing_index(
        np.asarray(order, dtype=np.int64),
        np.ascontiguousarray(travel_rad, dtype=float),
        np.ascontiguousarray(dp_m, dtype=float),
        np.ascontiguousarray(speed_limits_rad_s, dtype=float),
        _GRID_S,
        BLEND_FRACTION,
        MEAN_SPEED_FRACTION,
        MAX_LINEAR_SPEED_M_S,
    )
    return None if i < 0 else (DURATION_GRID_S[i], BLEND_FRACTION * DURATION_GRID_S[i])


def draw_trajectory(rng: np.random.Generator, run: int, kind: str, params: IKParameters) -> StudyTrajectory:
    """One trajectory through a singular configuration of ``kind``, drawn from ``rng``.

    The attempts are drawn :data:`ATTEMPTS_PER_BLOCK` at a time: configurations uniform within the ranges less
    :data:`RANGE_MARGIN_RAD`, directions from the standard normal (uniform on the sphere once normalised), half
    lengths uniform in :data:`HALF_LENGTH_M`, and for each a uniform order of the durations (the ranks of
    uniform keys); the first feasible one is the run's
    (:func:`~irb_drake.montecarlo.singular_lines.first_feasible_line`, compiled).
    """
    bits = sum(KIND_BITS[part] for part in kind.split("+"))
    lower, upper = IRB2000.lower_limits, IRB2000.upper_limits
    line = np.empty(LINE_SIZE)
    for _ in range(MAX_ATTEMPTS // ATTEMPTS_PER_BLOCK):
        q_draws = rng.uniform(lower + RANGE_MARGIN_RAD, upper - RANGE_MARGIN_RAD, size=(ATTEMPTS_PER_BLOCK, 6))
        directions = rng.normal(size=(ATTEMPTS_PER_BLOCK, 3))
        half_lengths = rng.uniform(*HALF_LENGTH_M, size=ATTEMPTS_PER_BLOCK)
        orders = rng.random((ATTEMPTS_PER_BLOCK, len(DURATION_GRID_S))).argsort(axis=1).astype(np.int64)
        found = first_feasible_line(
            bits,
            q_draws,
            directions,
            half_lengths,
            orders,
            _GEOMETRY,
            lower,
            upper,
            IRB2000.speed_limits,
            _GRID_S,
            RANGE_MARGIN_RAD,
            MAX_BRANCH_DISTANCE_RAD,
            BLEND_FRACTION,
            MEAN_SPEED_FRACTION,
            MAX_LINEAR_SPEED_M_S,
            line,
        )
        if found >= 0:
            start = tuple(float(x) for x in line[LINE_START : LINE_START + 6])
            dp = tuple(float(x) for x in line[LINE_DP : LINE_DP + 3])
            case = Case(f"run{run}", start, dp, float(line[LINE_DURATION]), float(line[LINE_BLEND]), params)
            q_s = line[LINE_Q_SINGULAR : LINE_Q_SINGULAR + 6].copy()
            return StudyTrajectory(run, kind, case, q_s, bool(line[LINE_END_REACHABLE]))
    raise RuntimeError(f"no feasible {kind} trajectory in {MAX_ATTEMPTS} draws")


def draw_run(seed: int, run: int, params: IKParameters, arm=None) -> StudyTrajectory:
    """Run ``run`` of the study of ``seed``: its kind in turn, drawn from ``default_rng([seed, run])``; on the IRb
    2000, or on ``arm``, a :class:`~irb_drake.montecarlo.arm_trajectories.StudyArm` (:mod:`.arm_trajectories`)."""
    rng = np.random.default_rng([seed, run])
    if arm is None:
        return draw_trajectory(rng, run, SINGULARITY_KINDS[run % len(SINGULARITY_KINDS)], params)
    return arm.draw(rng, run, params)


def draw_chunk(
    seed: int, chunk: int, chunk_size: int, params: IKParameters, count: int | None = None, arm=None
) -> list[StudyTrajectory]:
    """The trajectories of one chunk: ``count`` runs (default ``chunk_size``; fewer in a study's last chunk)
    from run ``chunk * chunk_size`` on (:func:`draw_run`)."""
    first = chunk * chunk_size
    last = first + (chunk_size if count is None else count)
    return [draw_run(seed, run, params, arm) for run in range(first, last)]
