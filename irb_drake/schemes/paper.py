"""The paper's scheme and its variants and ablations, each a :class:`~irb_drake.systems.DampedLeastSquaresIK`
with some of the case's parameters changed; the batch engine runs them all."""

from __future__ import annotations

from pydrake.systems.framework import LeafSystem

from irb_drake.io.parameters import IKParameters
from irb_drake.schemes.catalog import CatalogEntry
from irb_drake.systems.damped_least_squares_ik import DampedLeastSquaresIK
from irb_drake.systems.damped_least_squares_parameters import DROP_IN_IK

RANK = 0
#: What makes the drop-in's law, as its defaults (``DROP_IN_IK``) set it; the case keeps its own gains and sizes.
_DROP_IN_LAW = ("scheme", "estimator", "shaped_feedback", "limit_handling")


def _dls(name: str, label: str, description: str, **changes) -> CatalogEntry:
    def make(params: IKParameters) -> LeafSystem:
        return DampedLeastSquaresIK(scheme.parameters(params))

    scheme = CatalogEntry(name, label, description, make, changes)
    return scheme


SCHEMES = (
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
    _dls(
        "dls-drop-in",
        "DLS, the drop-in's law",
        "DLS with the estimates, the feedback shaped along the singular directions only and the joint ranges in the "
        "solve (DampedLeastSquaresIntegrator's defaults)",
        **{name: getattr(DROP_IN_IK, name) for name in _DROP_IN_LAW},
    ),
)
