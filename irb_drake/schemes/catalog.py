"""The singularity-handling schemes compared by ``irb-drake compare``, each a controller system.

All run in the same Diagram (trajectory source, controller, servo) and see
the case's epsilon and lambda_max where they have such parameters.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

from pydrake.systems.framework import LeafSystem

from irb_drake.io.parameters import IKParameters
from irb_drake.systems.damped_least_squares_ik import DampedLeastSquaresIK
from irb_drake.systems.resolved_rate_ik import VelocityLawIK


@dataclass(frozen=True)
class Scheme:
    name: str
    label: str
    description: str
    make: Callable[[IKParameters], LeafSystem]
    changes: dict | None = None
    """For a scheme of our controller, the changes to the case's parameters that make it; None otherwise."""

    @property
    def batchable(self) -> bool:
        """True when the batch engine (:func:`irb_drake.loop.closed_loop.simulate_batch`) can run it."""
        return self.changes is not None

    def parameters(self, params: IKParameters) -> IKParameters:
        """The case's parameters as this scheme of our controller runs them."""
        if self.changes is None:
            raise ValueError(f"{self.name} is not a scheme of our controller")
        return replace(params, **self.changes)


def _dls(name: str, label: str, description: str, **changes) -> Scheme:
    def make(params: IKParameters) -> LeafSystem:
        return DampedLeastSquaresIK(scheme.parameters(params))

    scheme = Scheme(name, label, description, make, changes)
    return scheme


def _drake(params: IKParameters) -> LeafSystem:
    from irb_drake.schemes.drake_diffik import DrakeDifferentialIK

    return VelocityLawIK("drake_differential_ik", DrakeDifferentialIK(), feedback_gain=params.feedback_gain)


def _kdl(params: IKParameters) -> LeafSystem:
    from irb_drake.schemes.kdl_wdls import KDLWeightedDLS

    law = KDLWeightedDLS(epsilon=params.epsilon, lambda_max=params.lambda_max)
    return VelocityLawIK("kdl_wdls", law, feedback_gain=params.feedback_gain)


def _moveit(params: IKParameters) -> LeafSystem:
    from irb_drake.schemes.moveit_servo import moveit_servo_velocity

    return VelocityLawIK("moveit_servo_scaling", moveit_servo_velocity, feedback_gain=params.feedback_gain)


def _moveit_scaled(params: IKParameters) -> LeafSystem:
    from irb_drake.schemes.moveit_servo import ARM_SCALED_THRESHOLDS, moveit_servo_velocity

    def law(q, v):
        return moveit_servo_velocity(q, v, **ARM_SCALED_THRESHOLDS)

    return VelocityLawIK("moveit_servo_scaling_arm_thresholds", law, feedback_gain=params.feedback_gain)


def _sdls(params: IKParameters) -> LeafSystem:
    from irb_drake.schemes.sdls import sdls_velocity

    return VelocityLawIK("selectively_damped_ls", sdls_velocity, feedback_gain=params.feedback_gain)


SCHEMES: dict[str, Scheme] = {
    s.name: s
    for s in (
        _dls("pinv", "plain inverse (lambda = 0)", "DLS with lambda_max = 0: J^-1 v", lambda_max=0.0),
        _dls("dls-constant", "constant damping", "lambda = lambda_max everywhere", scheme="dls", damping="constant"),
        _dls(
            "dls-exact",
            "variable damping, exact sigma6",
            "eq. 10 with sigma6 from a full SVD every cycle",
            scheme="dls",
            estimator="svd",
        ),
        _dls(
            "dls-one",
            "DLS, sigma6 estimate only",
            "eq. 10 with the sigma6 estimate alone (eqs. 11-13): no crossing detection",
            scheme="dls",
            estimator="one",
        ),
        _dls(
            "dls",
            "paper: DLS, on-line estimates",
            "eq. 10 with the sigma5/sigma6 estimates (ours)",
            scheme="dls",
            estimator="two",
        ),
        _dls(
            "wdls-one",
            "WDLS, sigma6 estimate only",
            "weighted DLS, eqs. 23-24, with the sigma6 estimate alone",
            scheme="wdls",
            estimator="one",
        ),
        _dls(
            "wdls",
            "paper: WDLS, on-line estimates",
            "weighted DLS, eqs. 23-24, with the estimates (ours)",
            scheme="wdls",
            estimator="two",
        ),
        Scheme(
            "drake-diffik",
            "Drake DifferentialIK (QP)",
            "DoDifferentialInverseKinematics: largest feasible scaling of v within speed and position limits",
            _drake,
        ),
        Scheme(
            "kdl-wdls",
            "Orocos KDL ChainIkSolverVel_wdls",
            "KDL's weighted DLS through PyKDL, eps and lambda of the case",
            _kdl,
        ),
        Scheme(
            "moveit-servo",
            "MoveIt Servo scaling (re-implemented)",
            "J^+ v scaled down as cond(J) goes from 17 to 30 (re-implemented from the documentation)",
            _moveit,
        ),
        Scheme(
            "moveit-servo-arm",
            "MoveIt Servo scaling, thresholds for this arm",
            "as above with thresholds 55 and 220: sigma6 = 0.04 and 0.01 at the arm's sigma1 of about 2.2",
            _moveit_scaled,
        ),
        Scheme(
            "sdls",
            "selectively damped LS (Buss and Kim 2005)",
            "per-singular-component clamping of the joint step",
            _sdls,
        ),
    )
}
