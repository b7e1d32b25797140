"""On-line estimates of the two smallest singular values (paper eqs. 11-17, 31-33).

One step of inverse iteration per control cycle on the damped normal matrix
``M = Jt^T Jt + lambda^2 I``, reusing its Cholesky factor ``G`` from the DLS
solve, so the controller never needs a full SVD after t = 0
(``docs/method.md`` section 4):

* sigma6: solve ``M x = v6_hat``; ``sigma6_hat^2 = 1/||x|| - lambda^2``;
  ``v6_hat <- x / ||x||`` (eqs. 11-13).
* sigma5, with the v6 direction deflated: solve ``M z = v5_hat``, then
  ``x5 = z - (v6_hat . z) v6_hat`` (eqs. 31-33, the product with
  ``H = M - (sigma6_hat^2 + lambda^2) v6_hat v6_hat^T`` of eqs. 14-15);
  ``sigma5_hat^2 = 1/||x5|| - lambda^2``; ``v5_hat <- x5 / ||x5||`` (eqs. 16-17).
* Crossing: when ``sigma5_hat < sigma6_hat`` the two estimates and their
  vectors are swapped, so sigma6_hat keeps tracking the smallest one.

Because ``||M^{-1} v|| <= 1/lambda_min(M)`` for a unit v, each estimate is an
upper bound of the singular value it tracks; rounding can still make
``1/||x|| - lambda^2`` a tiny negative number, which is clipped to zero.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .linalg import cholesky_solve


class SingularValueEstimate(NamedTuple):
    """Estimates of the two smallest singular values and their input vectors."""

    sigma5: np.ndarray  # (...,) second smallest singular value
    sigma6: np.ndarray  # (...,) smallest singular value
    v5: np.ndarray  # (..., 6) unit input singular vector of sigma5
    v6: np.ndarray  # (..., 6) unit input singular vector of sigma6

    def as_vector(self) -> np.ndarray:
        """Pack as ``[sigma5, sigma6, v5 (6), v6 (6)]``, shape (..., 14)."""
        return np.concatenate([self.sigma5[..., None], self.sigma6[..., None], self.v5, self.v6], axis=-1)

    @classmethod
    def from_vector(cls, x: np.ndarray) -> SingularValueEstimate:
        """Inverse of :meth:`as_vector`."""
        x = np.asarray(x, dtype=float)
        return cls(sigma5=x[..., 0], sigma6=x[..., 1], v5=x[..., 2:8], v6=x[..., 8:14])


ESTIMATE_SIZE = 14


def estimate_from_svd(J: np.ndarray) -> SingularValueEstimate:
    """Exact values from a full SVD of ``J`` (..., 6, 6): the start at t = 0."""
    _, sigma, Vt = np.linalg.svd(np.asarray(J, dtype=float))
    return SingularValueEstimate(sigma5=sigma[..., 4], sigma6=sigma[..., 5], v5=Vt[..., 4, :], v6=Vt[..., 5, :])


def _rayleigh_step(x: np.ndarray, lambda2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    norm = np.sqrt(np.einsum("...i,...i->...", x, x))
    sigma = np.sqrt(np.maximum(1.0 / norm - lambda2, 0.0))
    return sigma, x / norm[..., None]


def update_estimate(
    G: np.ndarray,
    estimate: SingularValueEstimate,
    lambda2: np.ndarray,
    track_sigma5: np.ndarray,
) -> tuple[SingularValueEstimate, np.ndarray]:
    """One inverse-iteration step of both estimates, then the swap on a crossing.

    Parameters
    ----------
    G : (..., 6, 6) upper Cholesky factor of ``M = Jt^T Jt + lambda^2 I``.
    estimate : the previous estimate.
    lambda2 : (...,) the damping squared that ``M`` was built with.
    track_sigma5 : (...,) bool; False estimates sigma6 only (eqs. 11-13) and
        leaves sigma5 and v5 as they were, so a crossing goes unnoticed.

    Returns
    -------
    (new estimate, crossed) where ``crossed`` (...,) is True where the two
    estimates were swapped this cycle.
    """
    rhs = np.stack([estimate.v6, estimate.v5], axis=-1)  # both solves share G
    x = cholesky_solve(G, rhs)
    sigma6, v6 = _rayleigh_step(x[..., 0], lambda2)
    z = x[..., 1]
    x5 = z - np.einsum("...i,...i->...", v6, z)[..., None] * v6
    sigma5, v5 = _rayleigh_step(x5, lambda2)

    track_sigma5 = np.asarray(track_sigma5, dtype=bool)
    if not track_sigma5.any():  # sigma6 only: sigma5 and v5 stay as they were, no crossing
        return SingularValueEstimate(estimate.sigma5, sigma6, estimate.v5, v6), np.zeros(np.shape(sigma6), bool)
    if not track_sigma5.all():
        sigma5 = np.where(track_sigma5, sigma5, estimate.sigma5)
        v5 = np.where(track_sigma5[..., None], v5, estimate.v5)
    crossed = track_sigma5 & (sigma5 < sigma6)
    if not crossed.any():
        return SingularValueEstimate(sigma5, sigma6, v5, v6), crossed
    swap = crossed[..., None]
    new = SingularValueEstimate(
        sigma5=np.where(crossed, sigma6, sigma5),
        sigma6=np.where(crossed, sigma5, sigma6),
        v5=np.where(swap, v6, v5),
        v6=np.where(swap, v5, v6),
    )
    return new, crossed
