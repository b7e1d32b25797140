"""The records the compiled law reads and writes, and the named places in the flat vectors that carry them.

Drake's ports and states and the batch engine's arrays carry vectors; the law reads its settings as
a typed record (:data:`CYCLE_SETTINGS`: a C struct with boolean flags and an enumerated weighting,
built from the vector once per cycle by ``settings_record``) and names every other place in a
vector here.  ``setup.py`` gives these definitions to the compiled code (``layout.pxd``, generated
from this file at build time: the struct, its constructor from a vector, and the integer constants).
"""

from __future__ import annotations

# --- settings: the controller's parameters (irb_drake.io.parameters.IKParameters.cycle_settings) ---------
#: The settings record: its fields, in the order of the settings vector, with their C types.  A ``bint`` field
#: is a flag (1.0 or 0.0 in the vector), a ``Py_ssize_t`` one a joint index (0-based), the ``int`` one a
#: weighting code (below).
CYCLE_SETTINGS = (
    ("epsilon", "double", "size of the singular region (eqs. 10, 24, 27)"),
    ("lambda_max", "double", "largest damping factor (eq. 10)"),
    ("w_min", "double", "smallest wrist weight (eq. 24); 1 for the unweighted scheme"),
    ("feedback_gain", "double", "K = feedback_gain * I [1/s] (eq. 25)"),
    ("track_sigma5", "bint", "estimate sigma5 too and swap on crossings (eqs. 14-17); else sigma6 only"),
    ("gain_shaping", "bint", "rho of eq. 27; else rho = 1 everywhere (an ablation)"),
    ("constant_damping", "bint", "lambda = lambda_max everywhere (a baseline)"),
    ("exact_svd", "bint", "the laws use the exact sigma6 of a full SVD every cycle (a baseline)"),
    ("wrist_joint_a", "Py_ssize_t", "the first of the two joints whose axes span the wrist normal of eq. 23"),
    ("wrist_joint_b", "Py_ssize_t", "the second of them"),
    ("weighting", "int", "the direction W = I - (1 - w) d d^T acts along: a weighting code"),
)
SETTINGS_SIZE = len(CYCLE_SETTINGS)


def settings_vector(**fields: float) -> list[float]:
    """The settings vector of the record with these ``fields`` (every field of :data:`CYCLE_SETTINGS`, by name)."""
    names = [name for name, _, _ in CYCLE_SETTINGS]
    if sorted(fields) != sorted(names):
        raise TypeError(f"settings_vector needs exactly the fields {names}, got {sorted(fields)}")
    return [float(fields[name]) for name in names]


def settings_record(vector):
    """The record of a settings vector, as the compiled law builds it (there, a C struct): flags are booleans,
    indices and codes integers."""
    from collections.abc import Callable
    from types import SimpleNamespace

    convert: dict[str, Callable[[float], object]] = {
        "double": float, "bint": lambda x: bool(x > 0.5), "Py_ssize_t": int, "int": int,
    }  # fmt: skip
    return SimpleNamespace(**{name: convert[kind](vector[i]) for i, (name, kind, _) in enumerate(CYCLE_SETTINGS)})


# --- the weighting codes (ik.weighting) -----------------------------------------------------------------
NO_WEIGHTING = 0
"""W = I (the DLS scheme)."""
WRIST_WEIGHTING = 1
"""d = [0; z_a x z_b], the wrist normal of eq. 23."""
SINGULAR_DIRECTION_WEIGHTING = 2
"""d = u6, the estimated output singular direction of the smallest singular value."""

# --- the estimate: [sigma5_hat, sigma6_hat, v5_hat (m), v6_hat (m)] (eqs. 11-17) --------------------
SIGMA5 = 0
SIGMA6 = 1
TASK_SIZE = 6
"""Rows of the Jacobian: the dimension of the end-effector task."""


def solve_size(n: int) -> int:
    """Size m of the damped system the cycle factors for an arm of ``n`` joints.

    ``n`` for the joint-space form of eq. 4 (n <= 6), 6 for the task-space form of a
    redundant arm (n > 6): ``(J J^T + lambda^2 I) y = v``, ``qdot = J^T y``.  The estimates'
    vectors have this size: input singular vectors v in joint space, output ones u in task space.
    """
    return min(n, TASK_SIZE)


def estimate_size(n: int) -> int:
    """Length of the estimate vector of an arm with ``n`` joints."""
    return 2 + 2 * solve_size(n)


def v5_slice(n: int) -> slice:
    return slice(2, 2 + solve_size(n))


def v6_slice(n: int) -> slice:
    return slice(2 + solve_size(n), 2 + 2 * solve_size(n))


# --- the cycle's scalar results, after the three per-joint blocks dq, qdot_dls, limited ----------------
DAMPING = 0
"""lambda actually used."""
WRIST_WEIGHT = 1
"""w of eq. 24."""
FEEDBACK_SHAPING = 2
"""rho of eq. 27."""
CROSSED = 3
"""1 when sigma5 and sigma6 were swapped this cycle."""
FALLBACK = 4
"""1 when the cycle was repeated with more damping."""
FAULT = 5
"""The input fault bit mask (irb_drake.control.faults), 0 when the inputs are fine."""
SCALARS = 6


def output_size(n: int) -> int:
    """Length of the cycle's output vector: dq (n), qdot_dls (n), limited (n), e (6), the scalars, d (6)."""
    return 3 * n + 6 + SCALARS + TASK_SIZE


def dq_slice(n: int) -> slice:
    """The joint increments to command [rad], within the limits."""
    return slice(0, n)


def qdot_slice(n: int) -> slice:
    """The DLS joint velocity before limiting [rad/s]."""
    return slice(n, 2 * n)


def limited_slice(n: int) -> slice:
    """1 where the limits changed a joint's increment."""
    return slice(2 * n, 3 * n)


def error_slice(n: int) -> slice:
    """The pose error e = [e_t [m]; e_o [rad]] of eq. 26."""
    return slice(3 * n, 3 * n + 6)


def scalar_index(n: int, name: int) -> int:
    """Index of one of the scalar results (``DAMPING`` ... ``FAULT``)."""
    return 3 * n + 6 + name


def direction_slice(n: int) -> slice:
    """The unit direction d of this cycle's weighting ``W = I - (1 - w) d d^T`` (zero without weighting)."""
    start = 3 * n + 6 + SCALARS
    return slice(start, start + TASK_SIZE)


# --- the work space: (WORK_SLOTS, D, D) matrices the cycle computes in, allocated once by its caller -----
WORK_WEIGHTED_JACOBIAN = 0
"""Jt = W J (6, n)."""
WORK_MATRIX = 1
"""The damped system's matrix (m, m)."""
WORK_FACTOR = 2
"""Its Cholesky factor G (m, m)."""
WORK_VECTORS = 3
"""One vector per row, the rows below."""
WORK_ESTIMATOR = 4
"""The inverse iteration's four vectors (4, m)."""
WORK_JACOBIAN = 5
"""The kinematics' Jacobian J (6, n)."""
WORK_ORIENTATION = 6
"""The kinematics' orientation R (3, 3)."""
WORK_AXES = 7
"""A serial chain's joint axes in the base frame (n, 3)."""
WORK_ORIGINS = 8
"""A serial chain's joint origins in the base frame (n, 3)."""
WORK_SVD = 9
"""Three slots (9, 10, 11) for a full SVD's columns, vectors and values
(:func:`irb_drake.control.estimator.estimate_from_svd`)."""
WORK_SLOTS = 12

# --- the rows of WORK_VECTORS ----------------------------------------------------------------------------
ROW_TASK_VELOCITY = 0
"""vt = W (v_d + rho K e) (6,)."""
ROW_RIGHT_HAND_SIDE = 1
"""y = Jt^T vt (m,)."""
ROW_FRESH_ESTIMATE = 2
"""This cycle's inverse-iteration step (2 + 2m,)."""
ROW_EXACT_ESTIMATE = 3
"""The exact-SVD baseline's estimate (2 + 2m,)."""
ROW_STEP = 4
"""T qdot before the limits (n,)."""
ROW_TASK_SOLUTION = 5
"""The task-space form's y of (J J^T + lambda^2 I) y = v (6,)."""
ROW_POSITION = 6
"""The kinematics' position p (3,)."""
ROW_KINEMATICS_POINT = 7
"""Where the kinematics are evaluated: q, or its stand-in (n,)."""
ROW_WRIST_CENTRE = 8
"""The closed form's wrist centre (3,)."""


def work_shape(n: int) -> tuple[int, int, int]:
    """Shape of the cycle's work space for an arm of ``n`` joints: ``(WORK_SLOTS, D, D)``."""
    side = max(2 + 2 * TASK_SIZE, n, ROW_WRIST_CENTRE + 1)
    return (WORK_SLOTS, side, side)
