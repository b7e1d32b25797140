"""Wrist weighting (eqs. 22-24): the weight law, the infeasible direction, eq. 23 in the paper's frame and the
weighted solve from the SVD of W J."""

from __future__ import annotations

import numpy as np
import pytest

from irb_drake.control.weighting import weight_columns, weight_vector, wrist_weight
from irb_drake.control.weighting import wrist_normal as _wrist_normal
from irb_drake.model.kinematics import kinematics
from tests.conftest import random_configurations


def wrist_normal(J):
    n = np.empty(3)
    _wrist_normal(np.ascontiguousarray(J), 3, 4, n)
    return n


def weight_rows(n, w, X):
    """The law's ``X <- W X`` along the wrist direction ``d = [0; n]``, in place: a vector, or columns."""
    weight = weight_vector if X.ndim == 1 else weight_columns
    weight(np.concatenate([np.zeros(3), n]), float(w), X)


def weighting_matrix(n, w):
    """The oracle: W = blockdiag(I_3, I_3 - (1 - w) n n^T) of eq. 23, formed."""
    W = np.eye(6)
    W[3:, 3:] -= (1.0 - w) * np.outer(n, n)
    return W


def test_weight_law_break_points():
    eps, w_min = 0.04, 0.1
    assert wrist_weight(0.04, eps, w_min) == 1.0
    assert wrist_weight(0.5, eps, w_min) == 1.0
    assert wrist_weight(0.0, eps, w_min) == pytest.approx(w_min)
    assert wrist_weight(0.02, eps, w_min) == pytest.approx(0.1 + 0.9 * 0.25)
    assert wrist_weight(eps * (1 - 1e-9), eps, w_min) == pytest.approx(1.0)  # continuous
    assert wrist_weight(0.0, eps, 1.0) == 1.0  # w_min = 1: unweighted everywhere


def test_weighting_scales_only_the_infeasible_angular_component(rng):
    k = kinematics(random_configurations(rng, 1)[0])
    n = wrist_normal(k.J)
    np.testing.assert_allclose(n, np.cross(k.z4, k.z5), atol=1e-15)
    np.testing.assert_allclose(n @ k.z4, 0, atol=1e-12)
    np.testing.assert_allclose(n @ k.z5, 0, atol=1e-12)
    W = weighting_matrix(n, 0.3)
    v = rng.normal(size=6)
    Wv = W @ v
    weighted = v.copy()
    weight_rows(n, 0.3, weighted)  # the law, without forming W
    np.testing.assert_allclose(weighted, Wv, atol=1e-15)
    JW = np.ascontiguousarray(k.J.copy())
    weight_rows(n, 0.3, JW)
    np.testing.assert_allclose(JW, W @ k.J, atol=1e-15)
    np.testing.assert_allclose(Wv[:3], v[:3])
    np.testing.assert_allclose(n @ Wv[3:], 0.3 * (n @ v[3:]))
    perpendicular = v[3:] - (n @ v[3:]) * n
    np.testing.assert_allclose(Wv[3:] - (n @ Wv[3:]) * n, perpendicular)
    np.testing.assert_allclose(weighting_matrix(n, 1.0), np.eye(6))


def test_infeasible_direction_at_the_wrist_singularity(rng):
    """At q5 = 0 no joint velocity produces angular velocity along n with zero linear velocity."""
    q = random_configurations(rng, 1)[0]
    q[4] = 0.0
    k = kinematics(q)
    n = wrist_normal(k.J)
    U = np.linalg.svd(k.J)[0]
    # the lost task direction u6 has a component along [0; n]
    assert abs(U[3:, 5] @ n) > 0.1


def _frame4_rotation(q):
    """R_04 of this table's modified Denavit-Hartenberg chain, formed here from the rows (docs/method.md, section 1):
    ``T_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(q_i + offset_i) TransZ(d_i)``, rotations only."""
    from irb_drake.model.robot import IRB2000

    def rot_x(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])

    def rot_z(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    R = np.eye(3)
    for row, angle in zip(IRB2000.dh[:4], q[:4], strict=True):
        R = R @ rot_x(row.alpha_rad) @ rot_z(angle + row.theta_offset_rad)
    return R


def test_eq_23_in_the_papers_frame_of_link_4_is_the_weighting_along_n(rng):
    """The paper: W = blockdiag(I, R4 diag(1, 1, w) R4^T), R4 a frame of link 4 whose z axis is the infeasible
    direction. Ours: W = blockdiag(I, I - (1 - w) n n^T), n = z4 x z5 from the Jacobian. In this table's frames the
    infeasible direction is frame 4's x axis, so the paper's R4 is R_04 with its axes relabelled (y, z, x)."""
    for q in random_configurations(rng, 50):
        R04 = _frame4_rotation(q)
        n = wrist_normal(kinematics(q).J)
        assert abs(float(np.dot(n, R04[:, 0]))) == pytest.approx(1.0, abs=1e-12)  # n is frame 4's x axis
        R4 = R04[:, [1, 2, 0]]
        assert np.linalg.det(R4) == pytest.approx(1.0)
        w = rng.uniform(0.1, 1.0)
        paper = np.eye(6)
        paper[3:, 3:] = R4 @ np.diag([1.0, 1.0, w]) @ R4.T
        X = np.eye(6)
        weight_rows(n, w, X)  # the law's W, applied to the identity
        np.testing.assert_allclose(X, paper, atol=1e-12)


@pytest.mark.parametrize(("w", "lam"), [(0.1, 0.04), (0.5, 0.01), (1.0, 0.04)])
def test_the_weighted_solve_is_eq_22_from_the_svd_of_w_j(rng, w, lam):
    """Eqs. 21-22: qdot = sum sigma~_i / (sigma~_i^2 + lambda^2) v~_i u~_i^T W v, from a full SVD of W J."""
    from tests.law import dls_solve

    for q in random_configurations(rng, 20):
        k = kinematics(q)
        n = wrist_normal(k.J)
        v = rng.normal(size=6)
        JW, vW = np.ascontiguousarray(k.J.copy()), v.copy()
        weight_rows(n, w, JW)  # the law's J~ = W J and W v
        weight_rows(n, w, vW)
        W = weighting_matrix(n, w)
        U, s, Vt = np.linalg.svd(W @ k.J)
        expected = Vt.T @ ((s / (s**2 + lam**2)) * (U.T @ (W @ v)))
        np.testing.assert_allclose(dls_solve(JW, vW, lam**2)[0], expected, rtol=1e-8, atol=1e-9)
