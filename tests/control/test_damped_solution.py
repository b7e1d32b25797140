"""DLS solution against the SVD formula (eq. 8), the damping law (eq. 10), the Cholesky path."""

from __future__ import annotations

import numpy as np
import pytest

from irb_drake.control.damping import damping_squared
from irb_drake.model.kinematics import jacobian
from tests.conftest import random_configurations
from tests.law import damped_normal_matrix, dls_solve, factor, solve


def dls_by_svd(J, v, lambda2):
    """Paper eq. 8: qdot = sum sigma_i / (sigma_i^2 + lambda^2) v_i u_i^T v."""
    U, s, Vt = np.linalg.svd(J)
    return Vt.T @ ((s / (s**2 + lambda2)) * (U.T @ v))


@pytest.mark.parametrize("lam", [0.0, 0.01, 0.04, 0.5])
def test_dls_solution_equals_svd_formula(rng, lam):
    for q in random_configurations(rng, 50):
        J = jacobian(q)
        v = rng.normal(size=6)
        qdot, G, ok = dls_solve(J, v, lam**2)
        assert ok
        np.testing.assert_allclose(qdot, dls_by_svd(J, v, lam**2), rtol=1e-8, atol=1e-9)
        np.testing.assert_allclose(G.T @ G, J.T @ J + lam**2 * np.eye(6), atol=1e-12)
        assert np.allclose(G, np.triu(G))


def test_cholesky_reports_indefinite_matrices_without_raising(rng):
    M = damped_normal_matrix(jacobian(random_configurations(rng, 1)[0]), 0.0)
    assert factor(M)[1]
    assert not factor(-M)[1]


def test_cholesky_solve_against_a_dense_solve(rng):
    M = damped_normal_matrix(jacobian(random_configurations(rng, 1)[0]), 0.01)
    G, _ = factor(M)
    for b in rng.normal(size=(3, 6)):
        np.testing.assert_allclose(M @ solve(G, b), b, atol=1e-9)
        np.testing.assert_allclose(solve(G, b), np.linalg.solve(M, b), rtol=1e-9, atol=1e-9)


def test_damping_law_break_points():
    eps, lam_max = 0.04, 0.05
    assert damping_squared(0.04, eps, lam_max, False) == 0.0  # border: no damping
    assert damping_squared(1.0, eps, lam_max, False) == 0.0
    assert damping_squared(0.0, eps, lam_max, False) == pytest.approx(lam_max**2)  # at the singularity
    assert damping_squared(0.02, eps, lam_max, False) == pytest.approx(0.75 * lam_max**2)
    # continuous at the border of the singular region
    assert damping_squared(eps * (1 - 1e-9), eps, lam_max, False) < 3e-9 * lam_max**2
    sigma = np.linspace(0, 0.1, 101)
    lam2 = np.array([damping_squared(x, eps, lam_max, False) for x in sigma])
    assert np.all(np.diff(lam2) <= 0)  # never increases as sigma grows
    assert damping_squared(0.5, eps, lam_max, True) == lam_max**2  # the constant-damping baseline


def test_dls_bound_of_the_damped_solution(rng):
    """||qdot|| <= ||v|| / (2 lambda): the feasibility the damping buys."""
    for q in random_configurations(rng, 50):
        J = jacobian(q)
        v = rng.normal(size=6)
        lam = 0.04
        qdot, _, _ = dls_solve(J, v, lam**2)
        assert np.linalg.norm(qdot) <= np.linalg.norm(v) / (2 * lam) * (1 + 1e-12)


@pytest.mark.parametrize("lam", [0.01, 0.04, 0.5])
def test_the_damped_solution_is_the_least_squares_trade_of_accuracy_and_feasibility(rng, lam):
    """Eq. 6: qdot minimizes ||v - J qdot||^2 + lambda^2 ||qdot||^2, here [J; lambda I] qdot = [v; 0] by LAPACK."""
    for q in random_configurations(rng, 20):
        J = jacobian(q)
        v = rng.normal(size=6)
        stacked = np.vstack([J, lam * np.eye(6)])
        best = np.linalg.lstsq(stacked, np.r_[v, np.zeros(6)], rcond=None)[0]
        np.testing.assert_allclose(dls_solve(J, v, lam**2)[0], best, rtol=1e-8, atol=1e-9)
