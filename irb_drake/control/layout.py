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
    (
        "shape_singular_directions",
        "bint",
        "rho shapes only the feedback along the estimated near-degenerate output "
        "directions u6 (and u5); else all of it (eq. 27, the paper)",
    ),
    (
        "limits_in_solve",
        "bint",
        "position limits as velocity bounds in the solve (a clamping loop) and the speed "
        "limits by scaling the whole increment; else each joint's increment is clipped after the solve (the paper)",
    ),
    ("posture_task", "bint", "a null-space posture task (n > 6): the vector continues with the posture's fields"),
    (
        "descent_at_rest",
        "bint",
        "with the target at rest, the increment only as far as it reduces |e|^2, or none "
        "(irb_drake.loop.closed_loop.descend_at_rest)",
    ),
)
SETTINGS_SIZE = len(CYCLE_SETTINGS)
#: What follows the settings record in the vector when ``posture_task`` is set (each n values): the nominal posture
#: ``qdot = ... + (I - Jt^+ Jt) K_c (q_nominal - q)`` moves toward, and the diagonal of ``K_c`` [1/s].
POSTURE_FIELDS = (
    ("nominal_joint_positions", "n", "value", "q_nominal [rad]"),
    ("joint_centering_gains", "n", "value", "the diagonal of K_c [1/s]"),
)


def settings_vector(**fields: float) -> list[float]:
    """The settings vector of the record with these ``fields`` (every field of :data:`CYCLE_SETTINGS`, by name)."""
    names = [name for name, _, _ in CYCLE_SETTINGS]
    if sorted(fields) != sorted(names):
        raise TypeError(f"settings_vector needs exactly the fields {names}, got {sorted(fields)}")
    return [float(fields[name]) for name in names]


def settings_with_posture(vector, nominal_rad, gains_1_s) -> list[float]:
    """A settings vector with the posture task of :data:`POSTURE_FIELDS` set: ``vector`` (a record without it), the
    nominal posture (n,) [rad] and the centering gains (n,) [1/s]."""
    names = [name for name, _, _ in CYCLE_SETTINGS]
    out = [float(x) for x in vector[:SETTINGS_SIZE]]
    out[names.index("posture_task")] = 1.0
    return out + [float(x) for x in nominal_rad] + [float(x) for x in gains_1_s]


def settings_record(vector):
    """The record of a settings vector, as the compiled law builds it (there, a C struct): flags are booleans,
    indices and codes integers."""
    from collections.abc import Callable
    from types import SimpleNamespace

    convert: dict[str, Callable[[float], object]] = {
        "double": float,
        "bint": lambda x: bool(x > 0.5),
        "Py_ssize_t": int,
        "int": int,
    }
    return SimpleNamespace(**{name: convert[kind](vector[i]) for i, (name, kind, _) in enumerate(CYCLE_SETTINGS)})


# --- the weighting codes (ik.weighting) -----------------------------------------------------------------
NO_WEIGHTING = 0
"""W = I (the DLS scheme)."""
WRIST_WEIGHTING = 1
"""d = [0; z_a x z_b], the wrist normal of eq. 23."""
SINGULAR_DIRECTION_WEIGHTING = 2
"""d = u6, the estimated output singular direction of the smallest singular value."""

# --- the records of vectors: the estimate and the cycle's result ----------------------------------------
# A record of vectors is a table of fields (name, size, kind, description), in the order of its vector.  A size is
# a number of values, or a letter: "n" (one per joint) or "m" (the damped system's size, ``solve_size(n)``).  The
# fields of a fixed size come first, so that their places depend on nothing; each field of a lettered size follows,
# one block each.  A kind says how to read a value: "value" a float, "flag" 1.0 or 0.0 (a boolean), "mask" an
# integer bit mask.  Each field has an integer code, its name in capitals: for a fixed-size field its index in the
# vector (``out[DAMPING]``), for a lettered one ``field_start(code, fixed_size, size)`` gives where it starts.

#: The estimate (eqs. 11-17), the controller's state: ``[sigma5_hat, sigma6_hat, v5_hat (m), v6_hat (m)]``.
ESTIMATE_FIELDS = (
    ("sigma5", 1, "value", "the estimate of the second smallest singular value of W J"),
    ("sigma6", 1, "value", "the estimate of the smallest singular value of W J"),
    ("v5", "m", "value", "its singular vector: an input vector (m = n), or an output one (m = 6 < n)"),
    ("v6", "m", "value", "the singular vector of sigma6"),
)

#: What one cycle computes (``irb_drake.control.cycle.dls_cycle``'s ``out``).
RESULT_FIELDS = (
    ("pose_error", 6, "value", "e = [e_t [m]; e_o [rad]] of eq. 26"),
    ("damping", 1, "value", "lambda actually used"),
    ("wrist_weight", 1, "value", "w of eq. 24"),
    ("feedback_shaping", 1, "value", "rho of eq. 27"),
    ("estimate_crossing", 1, "flag", "sigma5 and sigma6 were swapped this cycle"),
    ("damping_fallback", 1, "flag", "the cycle was repeated with more damping"),
    ("fault", 1, "mask", "the input fault bit mask (irb_drake.control.faults), 0 when the inputs are fine"),
    ("weighting_direction", 6, "value", "the unit d of this cycle's W = I - (1 - w) d d^T (zero without weighting)"),
    ("joint_increments", "n", "value", "the increments to command [rad], within the limits"),
    ("solved_joint_velocity", "n", "value", "the joint velocity the law solved for, before the limits [rad/s]"),
    ("command_limited", "n", "flag", "the limits changed this joint's increment"),
)


def _fixed_size(fields) -> int:
    return sum(size for _, size, _, _ in fields if isinstance(size, int))


def _codes(fields) -> dict[str, int]:
    """The integer code of each field of a record (see above)."""
    codes, fixed = {}, _fixed_size(fields)
    offset = block = 0
    for name, size, _, _ in fields:
        if isinstance(size, int):
            codes[name.upper()] = offset
            offset += size
        else:
            codes[name.upper()] = fixed + block
            block += 1
    return codes


ESTIMATE_FIXED_SIZE = _fixed_size(ESTIMATE_FIELDS)
RESULT_FIXED_SIZE = _fixed_size(RESULT_FIELDS)
# The fields' codes, by the rule above (``tests/control/test_layout.py`` holds them to it).
SIGMA5 = 0
SIGMA6 = 1
V5 = 2
V6 = 3
POSE_ERROR = 0
DAMPING = 6
WRIST_WEIGHT = 7
FEEDBACK_SHAPING = 8
ESTIMATE_CROSSING = 9
DAMPING_FALLBACK = 10
FAULT = 11
WEIGHTING_DIRECTION = 12
JOINT_INCREMENTS = 18
SOLVED_JOINT_VELOCITY = 19
COMMAND_LIMITED = 20
#: The posture's fields, after the settings record.
NOMINAL_JOINT_POSITIONS = 0
JOINT_CENTERING_GAINS = 1
TASK_SIZE = 6
"""Rows of the Jacobian: the dimension of the end-effector task."""


def field_start(code: int, fixed_size: int, size: int) -> int:
    """Where the field of ``code`` starts in its record's vector, whose fixed-size fields take ``fixed_size``
    values and whose lettered fields ``size`` each (``setup.py`` writes the same rule into ``layout.pxd``)."""
    return code if code < fixed_size else fixed_size + (code - fixed_size) * size


def solve_size(n: int) -> int:
    """Size m of the damped system the cycle factors for an arm of ``n`` joints.

    ``n`` for the joint-space form of eq. 4 (n <= 6), 6 for the task-space form of a
    redundant arm (n > 6): ``(J J^T + lambda^2 I) y = v``, ``qdot = J^T y``.  The estimates'
    vectors have this size: input singular vectors v in joint space, output ones u in task space.
    """
    return min(n, TASK_SIZE)


def _sizes(fields, n: int) -> dict[str, int]:
    letters = {"n": n, "m": solve_size(n)}
    return {name: size if isinstance(size, int) else letters[size] for name, size, _, _ in fields}


def _slices(fields, n: int) -> dict[str, slice]:
    slices, start = {}, 0
    for name, size in _sizes(fields, n).items():
        slices[name] = slice(start, start + size)
        start += size
    return slices


def estimate_size(n: int) -> int:
    """Length of the estimate vector of an arm with ``n`` joints."""
    return sum(_sizes(ESTIMATE_FIELDS, n).values())


def estimate_slices(n: int) -> dict[str, slice]:
    """Where each field of :data:`ESTIMATE_FIELDS` lies in the estimate vector of an arm of ``n`` joints."""
    return _slices(ESTIMATE_FIELDS, n)


def result_size(n: int) -> int:
    """Length of the cycle's result vector for an arm of ``n`` joints."""
    return sum(_sizes(RESULT_FIELDS, n).values())


def result_slices(n: int) -> dict[str, slice]:
    """Where each field of :data:`RESULT_FIELDS` lies in the result vector of an arm of ``n`` joints."""
    return _slices(RESULT_FIELDS, n)


def read_field(fields, name: str, values, n: int):
    """The field ``name`` of a record (``ESTIMATE_FIELDS`` or ``RESULT_FIELDS``) from its vector ``values`` (its
    last axis): an array for a field of more than one value, else a scalar, converted by its kind (a flag a
    bool, a mask an int); over leading axes, arrays of them."""
    kinds = {field: kind for field, _, kind, _ in fields}
    sizes = _sizes(fields, n)
    part = values[..., _slices(fields, n)[name]]
    if kinds[name] == "flag":
        part = part > 0.5
    elif kinds[name] == "mask":
        part = part.astype(int)
    if sizes[name] == 1:
        part = part[..., 0]
        return part.item() if part.ndim == 0 else part
    return part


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
WORK_FREE_JACOBIAN = 12
"""The weighted Jacobian of the joints the clamping loop leaves free (6, n)."""
WORK_SLOTS = 13

# --- the rows of WORK_VECTORS ----------------------------------------------------------------------------
ROW_TASK_VELOCITY = 0
"""vt = W (v_d + rho K e) (6,)."""
ROW_RIGHT_HAND_SIDE = 1
"""y = Jt^T vt (m,)."""
ROW_FRESH_ESTIMATE = 2
"""This cycle's inverse-iteration step (``estimate_size(n)``,)."""
ROW_EXACT_ESTIMATE = 3
"""The exact-SVD baseline's estimate (``estimate_size(n)``,)."""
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
ROW_LIMITED_VELOCITY = 9
"""The joint velocity within the limits of the solve (n,)."""
ROW_LOWER_BOUND = 10
"""Each joint's lowest velocity over the next period (n,)."""
ROW_UPPER_BOUND = 11
"""Each joint's highest velocity over the next period (n,)."""
ROW_CLAMPED = 12
"""1 for a joint held at its bound by the clamping loop, else 0 (n,)."""
ROW_POSTURE = 13
"""The posture task's joint velocity K_c (q_nominal - q) (n,)."""
ROW_RESIDUAL = 14
"""The task velocity left to the free joints (6,)."""
ROW_SECOND_DIRECTION = 15
"""The second near-degenerate output direction u5 (6,); the first, u6, is in ROW_RESIDUAL until the solve."""
ROW_FREE_VELOCITY = 16
"""The clamping loop's solution for the free joints (n,)."""
ROW_CORRECTION = 17
"""The weighted feedback correction W K e, shaped along the singular directions (6,)."""
ROW_TRIAL_MOTION = 18
"""The descent at rest: the end effector's motion J dq the increment predicts (6,)."""
ROW_TRIAL_POINT = 19
"""The descent at rest: the joint angles q + a dq it tries (n,)."""
ROW_TRIAL_ERROR = 20
"""The descent at rest: the pose error there (6,)."""


def work_shape(n: int) -> tuple[int, int, int]:
    """Shape of the cycle's work space for an arm of ``n`` joints: ``(WORK_SLOTS, D, D)``."""
    side = max(estimate_size(TASK_SIZE), n, ROW_TRIAL_ERROR + 1)
    return (WORK_SLOTS, side, side)
