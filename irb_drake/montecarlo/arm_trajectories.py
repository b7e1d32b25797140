"""Random Cartesian line trajectories for any arm (a ``[robot]`` table): its singular configurations found
numerically.

An arm from a URDF or SDF has no closed-form singular sets or inverse kinematics, so each run is drawn from its
kinematics (:class:`~irb_drake.model.plant_kinematics.PlantKinematics`) alone, with kinds that make sense for any
arm (:data:`ARM_KINDS`); a study takes those the arm has (:func:`arm_kinds`), in turn:

* ``wrist``, ``elbow``, ``shoulder`` (:data:`SINGULAR_KINDS`): a configuration ``q_s`` of that kind alone, inside the
  joint ranges (kept :data:`~irb_drake.montecarlo.trajectories.RANGE_MARGIN_RAD` from them), where sigma6 of J
  plus the kind's measure (:func:`~irb_drake.montecarlo.arm_lines.kind_measures`) is below :data:`SINGULAR_SIGMA`
  and the other two kinds' measures are at least :data:`KIND_SEPARATION`; and a line direction orthogonal to the
  translation part of J's lost output direction u6 (with the orientation held, the line stays in J's range, so
  the exact solution can pass through q_s).  The search: from a uniform random configuration,
  :data:`SEARCH_SWEEPS` sweeps over the joints in a random order; each joint takes the best of
  :data:`SEARCH_POINTS` values evenly spaced within +-``SEARCH_SPAN_RAD`` of where it is (halved at every sweep,
  clipped to its range), the others held, by that sum; it stops as soon as the sum is below the threshold, and
  starts again from a new configuration when the sweeps end above it.
* ``range limit``: one joint at a range limit, the others uniform; the line goes where that joint alone would move
  the end effector beyond its limit (its Jacobian column, outward).
* ``free``: a uniform random configuration and a random direction.

The line is held at the orientation of ``q_s`` and passes through its end-effector position halfway, as for the
IRb 2000 (:mod:`.trajectories`); the start (and the end, whose reach sets ``target_reachable``) is followed from
``q_s`` along the line in :data:`IK_SUBSTEPS` steps of damped Newton iterations (damped by the squared error
once that is below :data:`IK_DAMPING`, which converges from a singular ``q_s``), so it lies on the branch of
``q_s``; ``target_reachable`` says that the end was reached that way, within the ranges (another branch is not
sought).  Durations, blends and the speed rule are those of :mod:`.trajectories`.  Run r draws from
``default_rng([seed, r])`` only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irb_drake.errors import InputError, quote
from irb_drake.io.cases import Case
from irb_drake.io.parameters import IKParameters
from irb_drake.io.robot_spec import RobotSpec
from irb_drake.model.arm import compiled_arm
from irb_drake.montecarlo.arm_lines import follow_line, kind_measures, singular_search
from irb_drake.montecarlo.trajectories import (
    DURATION_GRID_S,
    HALF_LENGTH_M,
    MAX_ATTEMPTS,
    MAX_BRANCH_DISTANCE_RAD,
    RANGE_MARGIN_RAD,
    StudyTrajectory,
    line_timing,
)

#: The singular configurations of an arm, each found by its own measure (:func:`.arm_lines.kind_measures`).
SINGULAR_KINDS = ("wrist", "elbow", "shoulder")
#: The kinds every arm must have: a joint at a range limit, and a free configuration.
REGULAR_KINDS = ("range limit", "free")
ARM_KINDS = (*SINGULAR_KINDS, *REGULAR_KINDS)
#: A configuration is singular of a kind where sigma6 of J (6, n) plus the kind's measure is below this.
SINGULAR_SIGMA = 1e-3
#: A singular configuration is of one kind only: the other kinds' measures are at least this.
KIND_SEPARATION = 0.02
#: Draws a study makes, at its start, to find whether the arm has a singular kind within its ranges.
KIND_PROBE_DRAWS = 200
SEARCH_SWEEPS = 8
SEARCH_POINTS = 9
SEARCH_SPAN_RAD = 0.8
#: The line from q_s to the start (or the end) is followed in this many steps.
IK_SUBSTEPS = 10
#: Damped Newton iterations per step at most, their damping, and the pose error that ends them [m; rad].
IK_ITERATIONS = 30
IK_DAMPING = 1e-4
IK_TOLERANCE = 1e-10


def drawing_range(model) -> tuple[np.ndarray, np.ndarray]:
    """The joint ranges configurations are drawn from [rad or m]: the model's, kept
    :data:`~irb_drake.montecarlo.trajectories.RANGE_MARGIN_RAD` inside them, and one turn, [-pi, pi], for a joint
    without limits (a continuous joint)."""
    lower = np.where(np.isfinite(model.lower_limits_rad), model.lower_limits_rad + RANGE_MARGIN_RAD, -np.pi)
    upper = np.where(np.isfinite(model.upper_limits_rad), model.upper_limits_rad - RANGE_MARGIN_RAD, np.pi)
    return lower, np.maximum(upper, lower)


def _inside(model, q: np.ndarray, margin: float) -> bool:
    return bool(np.all(q >= model.lower_limits_rad + margin) and np.all(q <= model.upper_limits_rad - margin))


def singular_kind(q: np.ndarray, arm) -> str | None:
    """The kind of :data:`SINGULAR_KINDS` whose measure alone is below :data:`KIND_SEPARATION` at ``q``, or None
    (none is, or several are)."""
    measures = kind_measures(q, arm)
    near = [kind for kind, measure in zip(SINGULAR_KINDS, measures, strict=True) if measure < KIND_SEPARATION]
    return near[0] if len(near) == 1 else None


def find_singular_configuration(rng: np.random.Generator, model, arm, kind: str) -> np.ndarray | None:
    """A singular configuration of ``kind`` (:data:`SINGULAR_KINDS`) by the module's search, or None: from a uniform
    configuration, the joints of each sweep in an order of their own (the ranks of uniform keys)
    (:func:`~irb_drake.montecarlo.arm_lines.singular_search`, compiled, on ``arm``, the model's compiled arm)."""
    lower, upper = drawing_range(model)
    q = rng.uniform(lower, upper)
    orders = rng.random((SEARCH_SWEEPS, model.num_joints)).argsort(axis=1).astype(np.int64)
    found = singular_search(q, orders, lower, upper, arm, SEARCH_SPAN_RAD, SEARCH_POINTS, SINGULAR_SIGMA, kind)
    return q if found < SINGULAR_SIGMA and singular_kind(q, arm) == kind else None


def _line_end(arm, q_s: np.ndarray, R: np.ndarray, p_from: np.ndarray, p_to: np.ndarray) -> np.ndarray | None:
    """Joint angles at ``p_to`` with orientation ``R``, followed from ``q_s`` (at ``p_from``) along the line in
    :data:`IK_SUBSTEPS` steps of damped Newton iterations; None where a step does not converge
    (:func:`~irb_drake.montecarlo.arm_lines.follow_line`, compiled)."""
    q = np.array(q_s, dtype=float)
    reached = follow_line(
        q, np.ascontiguousarray(R, dtype=float), p_from, p_to, arm, IK_SUBSTEPS, IK_ITERATIONS, IK_DAMPING, IK_TOLERANCE
    )
    return q if reached else None


def _draw_middle(rng: np.random.Generator, model, arm, kind: str) -> tuple[np.ndarray, np.ndarray] | None:
    """``q_s`` and the line's direction (3,) for ``kind``, or None where the draw failed."""
    lower, upper = drawing_range(model)
    direction = rng.normal(size=3)
    if kind in SINGULAR_KINDS:
        q_s = find_singular_configuration(rng, model, arm, kind)
        if q_s is None:
            return None
        u6 = np.linalg.svd(model.pose_and_jacobian(q_s)[2])[0][:3, 5]  # the lost output direction, translation part
        if np.linalg.norm(u6) > 1e-9:  # the line keeps to J's range: the arm can move along it both ways
            direction -= (direction @ u6) / (u6 @ u6) * u6
        return q_s, direction
    q_s = rng.uniform(lower, upper)
    if kind == "free":
        return q_s, direction
    j = int(rng.integers(model.num_joints))
    upward = bool(rng.integers(2))
    q_s[j] = model.upper_limits_rad[j] if upward else model.lower_limits_rad[j]
    if not np.isfinite(q_s[j]):  # a joint without limits has no range limit to go to
        return None
    column = model.pose_and_jacobian(q_s)[2][:3, j]
    if np.linalg.norm(column) < 1e-6:  # the joint does not move the end effector here
        return None
    return q_s, column * (1.0 if upward else -1.0)


def _touches_singular_region(model, configurations, epsilon: float) -> bool:
    """Whether sigma6 of J is below ``epsilon`` (the singular region) at one of ``configurations`` (None: none)."""
    for q in configurations:
        if q is not None and np.linalg.svd(model.pose_and_jacobian(q)[2], compute_uv=False)[5] < epsilon:
            return True
    return False


@dataclass(frozen=True)
class StudyArm:
    """The arm a study draws its runs for: its kinematics, its ``[robot]`` table as a spec, and its kinds."""

    model: object
    """The arm's kinematics (a :class:`~irb_drake.model.plant_kinematics.PlantKinematics`)."""
    robot: RobotSpec
    kinds: tuple[str, ...]
    """What the runs pass through, in turn (:func:`arm_kinds`)."""

    def draw(self, rng: np.random.Generator, run: int, params: IKParameters) -> StudyTrajectory:
        """Run ``run``: its kind in turn, drawn from ``rng`` (:func:`draw_arm_trajectory`)."""
        return draw_arm_trajectory(rng, run, self.kinds[run % len(self.kinds)], params, self.model, self.robot)


def lacking_kinds(kinds: tuple[str, ...]) -> tuple[str, ...]:
    """The singular kinds a study's ``kinds`` leave out: those its arm was found not to have."""
    return tuple(kind for kind in SINGULAR_KINDS if kind not in kinds)


def arm_kinds(model, robot: RobotSpec) -> tuple[str, ...]:
    """The kinds of :data:`ARM_KINDS` this arm's runs can be drawn for: each singular kind found within its ranges in
    :data:`KIND_PROBE_DRAWS` draws (of a generator seeded 0; an arm without it, as an elbow whose stretched pose
    lies beyond its range, has none), then ``range limit`` and ``free``; an arm must have a singular kind, and the
    other two (an :class:`~irb_drake.errors.InputError` naming ``--robot`` otherwise)."""
    arm = compiled_arm(model)
    rng = np.random.default_rng(0)
    found = tuple(
        kind
        for kind in SINGULAR_KINDS
        if any(find_singular_configuration(rng, model, arm, kind) is not None for _ in range(KIND_PROBE_DRAWS))
    )
    if not found:  # a study of singularities needs one
        raise InputError(
            "--robot",
            f"no singular configuration of {quote(model.name)} within its joint ranges in "
            f"{KIND_PROBE_DRAWS} draws of each kind",
        )
    for kind in REGULAR_KINDS:
        draw_arm_trajectory(rng, 0, kind, IKParameters(), model, robot)
    return (*found, *REGULAR_KINDS)


def draw_arm_trajectory(
    rng: np.random.Generator, run: int, kind: str, params: IKParameters, model, robot: RobotSpec
) -> StudyTrajectory:
    """One trajectory of ``kind`` (:data:`ARM_KINDS`) for the arm of ``model``, drawn from ``rng``."""
    arm = compiled_arm(model)
    for _ in range(MAX_ATTEMPTS):
        middle = _draw_middle(rng, model, arm, kind)
        half_length = rng.uniform(*HALF_LENGTH_M)
        order = rng.permutation(len(DURATION_GRID_S))
        if middle is None:
            continue
        q_s, direction = middle
        p_s, R_s, _ = model.pose_and_jacobian(q_s)
        step = half_length * direction / np.linalg.norm(direction)
        start = _line_end(arm, q_s, R_s, p_s, p_s - step)
        if start is None or not _inside(model, start, RANGE_MARGIN_RAD):
            continue
        if np.abs(start - q_s).max() > MAX_BRANCH_DISTANCE_RAD:
            continue
        end = _line_end(arm, q_s, R_s, p_s, p_s + step)
        reachable = end is not None and _inside(model, end, 0.0)
        if kind not in SINGULAR_KINDS and _touches_singular_region(model, (q_s, start, end), params.epsilon):
            continue  # a range-limit or free run is not also a singular one: the kinds do not overlap
        travel = np.abs(end - start) if reachable else 2 * np.abs(q_s - start)
        timing = line_timing(order, travel, 2 * step, model.speed_limits_rad_s)
        if timing is not None:
            case = Case(f"run{run}", tuple(start), tuple(2 * step), *timing, params, robot=robot)
            return StudyTrajectory(run, kind, case, q_s, reachable)
    raise InputError("--robot", f"no feasible {kind} trajectory of {quote(model.name)} in {MAX_ATTEMPTS} draws")
