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
from irb_drake.model.inverse_kinematics import inverse_kinematics
from irb_drake.model.kinematics import kinematics, shoulder_singular_q2
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000
from irb_drake.motion.blended_line import cruise_speed_m_s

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


def _singular_configuration(rng: np.random.Generator, kind: str) -> np.ndarray | None:
    lower, upper = IRB2000.lower_limits + RANGE_MARGIN_RAD, IRB2000.upper_limits - RANGE_MARGIN_RAD
    q = rng.uniform(lower, upper)
    parts = kind.split("+")
    if "wrist" in parts:
        q[4] = 0.0
    if "reach" in parts:
        q[2] = IRB2000.upper_limits[2]
    if "shoulder" in parts:
        q2 = shoulder_singular_q2(q[2])
        if q2 is None or not lower[1] <= q2 <= upper[1]:
            return None
        q[1] = q2
    return q


def _within_ranges(q: np.ndarray, margin: float) -> bool:
    return bool(np.all(q >= IRB2000.lower_limits + margin) and np.all(q <= IRB2000.upper_limits - margin))


def line_timing(
    order: np.ndarray, travel_rad: np.ndarray, dp_m: np.ndarray, speed_limits_rad_s: np.ndarray
) -> tuple[float, float] | None:
    """The first duration of :data:`DURATION_GRID_S`, in the drawn ``order``, that keeps the mean joint speeds of
    ``travel_rad`` under :data:`MEAN_SPEED_FRACTION` of the limits and the line ``dp_m``'s cruise speed under the
    fault gate's; with its blend: ``(duration_s, blend_s)``, or None where none does."""
    for i in order:
        duration = DURATION_GRID_S[i]
        blend = BLEND_FRACTION * duration
        if np.any(travel_rad / duration > MEAN_SPEED_FRACTION * speed_limits_rad_s):
            continue
        if cruise_speed_m_s(dp_m, duration, blend) > MAX_LINEAR_SPEED_M_S:
            continue
        return duration, blend
    return None


def draw_trajectory(rng: np.random.Generator, run: int, kind: str, params: IKParameters) -> StudyTrajectory:
    """One trajectory through a singular configuration of ``kind``, drawn from ``rng``."""
    for _ in range(MAX_ATTEMPTS):
        q_s = _singular_configuration(rng, kind)
        direction = rng.normal(size=3)
        half_length = rng.uniform(*HALF_LENGTH_M)
        order = rng.permutation(len(DURATION_GRID_S))
        if q_s is None:
            continue
        pose = kinematics(q_s)
        step = half_length * direction / np.linalg.norm(direction)
        start = inverse_kinematics(pose.p_m - step, pose.R, q_s)
        if not start.reachable or not _within_ranges(start.q_rad, RANGE_MARGIN_RAD):
            continue
        if np.abs(start.q_rad - q_s).max() > MAX_BRANCH_DISTANCE_RAD:
            continue
        end = inverse_kinematics(pose.p_m + step, pose.R, q_s)
        travel = np.abs(end.q_rad - start.q_rad) if end.reachable else 2 * np.abs(q_s - start.q_rad)
        timing = line_timing(order, travel, 2 * step, IRB2000.speed_limits)
        if timing is not None:
            case = Case(f"run{run}", tuple(start.q_rad), tuple(2 * step), *timing, params)
            return StudyTrajectory(run, kind, case, q_s, bool(end.reachable))
    raise RuntimeError(f"no feasible {kind} trajectory in {MAX_ATTEMPTS} draws")


def draw_run(seed: int, run: int, params: IKParameters, arm=None) -> StudyTrajectory:
    """Run ``run`` of the study of ``seed``: its kind in turn, drawn from ``default_rng([seed, run])``; on the IRb
    2000, or on ``arm``, a ``(model, robot spec)`` pair (:mod:`.arm_trajectories`)."""
    rng = np.random.default_rng([seed, run])
    if arm is None:
        return draw_trajectory(rng, run, SINGULARITY_KINDS[run % len(SINGULARITY_KINDS)], params)
    from irb_drake.montecarlo.arm_trajectories import ARM_KINDS, draw_arm_trajectory

    model, robot = arm
    return draw_arm_trajectory(rng, run, ARM_KINDS[run % len(ARM_KINDS)], params, model, robot)


def draw_chunk(
    seed: int, chunk: int, chunk_size: int, params: IKParameters, count: int | None = None, arm=None
) -> list[StudyTrajectory]:
    """The trajectories of one chunk: ``count`` runs (default ``chunk_size``; fewer in a study's last chunk)
    from run ``chunk * chunk_size`` on (:func:`draw_run`)."""
    first = chunk * chunk_size
    last = first + (chunk_size if count is None else count)
    return [draw_run(seed, run, params, arm) for run in range(first, last)]
