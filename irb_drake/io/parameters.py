"""Parameters of the DLS inverse-kinematics controller, validated once."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irb_drake.control import layout
from irb_drake.errors import InputError
from irb_drake.io.validation import check_bool, check_choice, check_number
from irb_drake.model.robot import CONTROL_PERIOD_S

SCHEMES = ("dls", "wdls")
ESTIMATORS = ("one", "two", "svd")
DAMPING_LAWS = ("variable", "constant")
#: ``ik.shaped_feedback``: what rho of eq. 27 shapes (irb_drake.control.feedback).
SHAPED_FEEDBACK = ("all", "singular_directions")
#: ``ik.limit_handling``: where the joint limits act (irb_drake.control.bounded_solve).
LIMIT_HANDLINGS = ("clip", "in_solve")
#: ``ik.weighting``: the direction of the WDLS weighting (irb_drake.control.weighting), by layout code.
WEIGHTINGS = {
    "none": layout.NO_WEIGHTING,
    "wrist": layout.WRIST_WEIGHTING,
    "singular_direction": layout.SINGULAR_DIRECTION_WEIGHTING,
}

#: Smallest size of the singular region: below it ``(sigma6_hat / epsilon)^2`` of eqs. 10 and 24 can overflow.
MIN_EPSILON = 1e-6
#: Largest epsilon and lambda_max accepted (the IRb 2000's largest singular value is about 2).
MAX_SINGULAR_VALUE_PARAMETER = 10.0
#: Largest feedback gain [1/s]: K T <= 1 keeps the discrete correction from overshooting.
MAX_FEEDBACK_GAIN = 1.0 / CONTROL_PERIOD_S


def _default_weighting(scheme: str) -> str:
    return "wrist" if scheme == "wdls" else "none"


@dataclass(frozen=True)
class IKParameters:
    """Damped least-squares controller parameters (``docs/method.md``, sections 3-6).

    The defaults are the paper's Trajectory 1 values with the plain DLS scheme.
    """

    scheme: str = "dls"
    """``"dls"`` (eq. 4) or ``"wdls"`` (weighted, eqs. 20-24)."""
    epsilon: float = 0.04
    """Size of the singular region, sigma6_hat < epsilon (eq. 10); in [1e-6, 10]."""
    lambda_max: float = 0.04
    """Largest damping factor (eq. 10); in [0, 10] (0 gives the plain inverse)."""
    w_min: float = 0.1
    """Smallest wrist weight (eq. 24), in [0, 1]; used by ``"wdls"`` only."""
    feedback_gain: float = 0.0
    """Feedback correction gain K = feedback_gain * I [1/s] (eq. 25); 0 switches it off."""
    estimator: str = "two"
    """``"two"``: estimate sigma5 and sigma6 and swap on crossings (eqs. 11-17);
    ``"one"``: sigma6 only (eqs. 11-13); ``"svd"``: the exact values from a full
    SVD every cycle (a baseline that isolates the estimator's effect)."""
    damping: str = "variable"
    """``"variable"``: eq. 10; ``"constant"``: lambda = lambda_max everywhere (a baseline)."""
    gain_shaping: bool = True
    """Shape the feedback gain with rho (eq. 27), switching it off inside the
    singular region; False keeps rho = 1 everywhere (an ablation of the paper's choice)."""
    weighting: str | None = None
    """The direction ``"wdls"`` weights: ``"wrist"`` (eq. 23, the two ``wrist_joints``) or
    ``"singular_direction"`` (the estimated output singular direction u6, for any arm);
    ``"none"`` for ``"dls"``.  Default: ``"wrist"`` for ``"wdls"``, ``"none"`` for ``"dls"``."""

    shaped_feedback: str = "all"
    """What rho of eq. 27 shapes: ``"all"`` the whole correction (the paper: no feedback at all inside the
    singular region); ``"singular_directions"`` only its components along the estimated near-degenerate output
    directions u6 (and u5), so that the rest of the error is still corrected there (beyond the paper)."""
    limit_handling: str = "clip"
    """``"clip"``: each joint's increment is clipped to its speed limit and range after the solve (the paper's
    robot); ``"in_solve"``: the ranges are velocity bounds inside the solve, a joint at its bound leaving it, and
    the speed limits scale the whole increment (beyond the paper)."""
    descent_at_rest: bool = False
    """With the target at rest, take each increment only as far as it reduces the pose error ``|e|^2`` as the
    Jacobian predicts, halving it up to four times (Armijo's rule), and hold still where no such step does.  Out
    of reach, the arm then settles at a local minimum of the error instead of chattering about it (beyond the
    paper; :func:`irb_drake.loop.closed_loop.descend_at_rest`)."""

    def __post_init__(self):
        check_choice("ik.scheme", self.scheme, SCHEMES)
        check_number("ik.epsilon", self.epsilon, minimum=MIN_EPSILON, maximum=MAX_SINGULAR_VALUE_PARAMETER)
        check_number("ik.lambda_max", self.lambda_max, minimum=0.0, maximum=MAX_SINGULAR_VALUE_PARAMETER)
        check_number("ik.w_min", self.w_min, minimum=0.0, maximum=1.0)
        check_number("ik.feedback_gain", self.feedback_gain, minimum=0.0, maximum=MAX_FEEDBACK_GAIN, unit="1/s")
        check_choice("ik.estimator", self.estimator, ESTIMATORS)
        check_bool("ik.gain_shaping", self.gain_shaping)
        check_choice("ik.damping", self.damping, DAMPING_LAWS)
        check_choice("ik.shaped_feedback", self.shaped_feedback, SHAPED_FEEDBACK)
        check_choice("ik.limit_handling", self.limit_handling, LIMIT_HANDLINGS)
        check_bool("ik.descent_at_rest", self.descent_at_rest)
        if self.weighting is not None:
            check_choice("ik.weighting", self.weighting, tuple(WEIGHTINGS))
            if self.weighting == _default_weighting(self.scheme):  # one form for equal parameters: None
                object.__setattr__(self, "weighting", None)
        if (self.weighting_direction == "none") != (self.scheme == "dls"):
            wanted = '"none"' if self.scheme == "dls" else '"wrist" or "singular_direction"'
            raise InputError("ik.weighting", f'scheme "{self.scheme}" takes {wanted}, got "{self.weighting}"')
        for name in ("epsilon", "lambda_max", "w_min", "feedback_gain"):  # ints given (1, 12) are stored as floats
            object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def weighting_direction(self) -> str:
        """``weighting``, or its default for the scheme."""
        return self.weighting if self.weighting is not None else _default_weighting(self.scheme)

    def cycle_settings(self, wrist_joints: tuple[int, int] = (3, 4)) -> np.ndarray:
        """The settings vector of :func:`irb_drake.control.cycle.dls_cycle` (:mod:`irb_drake.control.layout`).

        ``wrist_joints`` are the 0-based indices of the joints whose axes span the wrist normal
        (joints 4 and 5 of the IRb 2000).
        """
        vector = layout.settings_vector(
            epsilon=self.epsilon,
            lambda_max=self.lambda_max,
            w_min=self.w_min if self.scheme == "wdls" else 1.0,
            feedback_gain=self.feedback_gain,
            track_sigma5=self.estimator == "two",
            gain_shaping=self.gain_shaping,
            constant_damping=self.damping == "constant",
            exact_svd=self.estimator == "svd",
            wrist_joint_a=wrist_joints[0],
            wrist_joint_b=wrist_joints[1],
            weighting=WEIGHTINGS[self.weighting_direction],
            shape_singular_directions=self.shaped_feedback == "singular_directions",
            limits_in_solve=self.limit_handling == "in_solve",
            posture_task=False,
            descent_at_rest=self.descent_at_rest,
        )
        return np.array(vector)
