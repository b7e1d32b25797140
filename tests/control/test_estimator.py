"""Singular-value estimates: convergence to the full SVD, deflation, and the swap on a crossing."""

from __future__ import annotations

import numpy as np
import pytest

from irb_drake.control.estimator import SingularValueEstimate
from irb_drake.model.kinematics import jacobian
from tests import law
from tests.conftest import random_configurations


def cholesky_upper(M):
    return law.factor(M)


def damped_normal_matrix(J, lambda2):
    return law.damped_normal_matrix(J, lambda2)


def estimate_from_svd(J) -> SingularValueEstimate:
    return SingularValueEstimate.from_vector(law.estimate_from_svd(J))


def update_estimate(G, estimate: SingularValueEstimate, lambda2, track_sigma5):
    """One step of the law's estimator on the named view of the estimate vector."""
    out, crossed = law.update_estimate(G, estimate.as_vector(), lambda2, track_sigma5)
    return SingularValueEstimate.from_vector(out), crossed


def matrix_with_singular_values(rng, sigma):
    U, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    return U @ np.diag(sigma) @ V.T, V


def iterate(J, estimate, lambda2, steps, track_sigma5=True):
    G, ok = cholesky_upper(damped_normal_matrix(J, lambda2))
    assert ok
    crossings = 0
    for _ in range(steps):
        estimate, crossed = update_estimate(G, estimate, lambda2, track_sigma5)
        crossings += int(crossed)
    return estimate, crossings


def random_unit(rng, n=6):
    x = rng.normal(size=n)
    return x / np.linalg.norm(x)


def test_estimates_converge_to_full_svd_at_a_fixed_configuration(rng):
    for q in random_configurations(rng, 20):
        J = jacobian(q)
        _, s, Vt = np.linalg.svd(J)
        v6 = random_unit(rng)
        v5 = random_unit(rng)
        v5 -= (v5 @ v6) * v6
        v5 /= np.linalg.norm(v5)
        start = SingularValueEstimate(np.array(1.0), np.array(1.0), v5, v6)
        for lam2 in (0.0, 0.04**2):
            est, _ = iterate(J, start, lam2, 300)
            np.testing.assert_allclose(est.sigma6, s[5], rtol=1e-6)
            np.testing.assert_allclose(est.sigma5, s[4], rtol=1e-6)
            assert abs(abs(est.v6 @ Vt[5]) - 1) < 1e-8
            assert abs(abs(est.v5 @ Vt[4]) - 1) < 1e-8


def test_estimate_is_an_upper_bound_and_stays_unit_and_orthogonal(rng):
    J, _ = matrix_with_singular_values(rng, [2.0, 1.5, 1.0, 0.7, 0.3, 0.05])
    est = SingularValueEstimate(np.array(1.0), np.array(1.0), *np.linalg.qr(rng.normal(size=(6, 2)))[0].T)
    G, _ = cholesky_upper(damped_normal_matrix(J, 0.0))
    for _ in range(20):
        est, _ = update_estimate(G, est, 0.0, True)
        assert est.sigma6 >= 0.05 - 1e-12
        assert est.sigma5 >= 0.3 - 1e-12 or est.sigma5 >= est.sigma6
        assert abs(np.linalg.norm(est.v6) - 1) < 1e-12
        assert abs(np.linalg.norm(est.v5) - 1) < 1e-12
        assert abs(est.v5 @ est.v6) < 1e-12


def test_start_from_svd_is_a_fixed_point(rng):
    J = jacobian(random_configurations(rng, 1)[0])
    est0 = estimate_from_svd(J)
    est, crossings = iterate(J, est0, 0.0, 1)
    assert crossings == 0
    np.testing.assert_allclose(est.sigma6, est0.sigma6, rtol=1e-9)
    np.testing.assert_allclose(est.sigma5, est0.sigma5, rtol=1e-9)


def test_swap_on_a_crossing(rng):
    """The singular values crossed: the sigma6 estimate holds the vector of the larger one."""
    sigma = np.array([2.0, 1.5, 1.0, 0.7, 0.02, 0.01])
    J, V = matrix_with_singular_values(rng, sigma)
    # stale estimate: the v6 estimate points along the input vector of sigma5 and vice versa
    stale = SingularValueEstimate(np.array(0.01), np.array(0.02), v5=V[:, 5], v6=V[:, 4])
    G, _ = cholesky_upper(damped_normal_matrix(J, 0.0))
    est, crossed = update_estimate(G, stale, 0.0, True)
    assert crossed
    np.testing.assert_allclose(est.sigma6, 0.01, rtol=1e-9)
    np.testing.assert_allclose(est.sigma5, 0.02, rtol=1e-9)
    assert abs(abs(est.v6 @ V[:, 5]) - 1) < 1e-9


def test_sigma6_only_follows_the_wrong_value_after_a_crossing(rng):
    """Without the sigma5 estimate the crossing goes unnoticed (paper, Trajectory 2 case b)."""
    sigma = np.array([2.0, 1.5, 1.0, 0.7, 0.02, 0.01])
    J, V = matrix_with_singular_values(rng, sigma)
    stale = SingularValueEstimate(np.array(0.01), np.array(0.02), v5=V[:, 5], v6=V[:, 4])
    G, _ = cholesky_upper(damped_normal_matrix(J, 0.0))
    est, crossed = update_estimate(G, stale, 0.0, False)
    assert not crossed
    np.testing.assert_allclose(est.sigma6, 0.02, rtol=1e-9)  # tracks sigma5, not the smallest
    np.testing.assert_array_equal(est.v5, stale.v5)  # untouched


def test_vector_packing_round_trip(rng):
    est = estimate_from_svd(jacobian(random_configurations(rng, 1)[0]))
    back = SingularValueEstimate.from_vector(est.as_vector())
    for a, b in zip(est, back, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("n", [6, 7, 9])
def test_the_start_s_full_svd_matches_lapack_values_and_vectors(rng, n):
    """The law's start takes sigma5, sigma6 and their vectors (input ones for n <= 6, output ones for n > 6) and
    u6 from the compiled Jacobi SVD: LAPACK's, to rounding, each vector up to its sign."""
    from irb_drake.control.estimator import estimate_and_direction_from_svd

    for scale in (1.0, 1e-6):  # the smallest singular value of order one, and nearly singular
        J = rng.normal(size=(6, n))
        U, s, Vt = np.linalg.svd(J)
        s_set = s.copy()
        s_set[-1] *= scale
        J = (U[:, :6] * s_set) @ Vt[:6]
        U, s, Vt = np.linalg.svd(J)
        m = min(6, n)
        est, u6 = np.empty(2 + 2 * m), np.empty(6)
        estimate_and_direction_from_svd(J, est, u6, np.empty((3, max(6, n), max(6, n))))
        np.testing.assert_allclose(est[:2], s[m - 2 : m], rtol=1e-9, atol=1e-15)
        vectors = (Vt[m - 2], Vt[m - 1]) if n <= 6 else (U[:, m - 2], U[:, m - 1])
        for got, want in zip((est[2 : 2 + m], est[2 + m :]), vectors, strict=True):
            assert abs(abs(got @ want) - 1.0) < 1e-9
        assert abs(abs(u6 @ U[:, 5]) - 1.0) < 1e-9
