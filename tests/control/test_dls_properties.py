"""Property tests of the DLS solution: the normal equations, the DLS bound, the inverse when well conditioned, and
the unit weight."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from irb_drake.model.kinematics import kinematics
from irb_drake.model.robot import IRB2000
from tests.control.test_weighting import weight_rows, weighting_matrix, wrist_normal
from tests.law import dls_solve

configurations = st.lists(st.floats(0.0, 1.0), min_size=6, max_size=6).map(
    lambda u: IRB2000.lower_limits + np.array(u) * (IRB2000.upper_limits - IRB2000.lower_limits)
)
velocities = st.lists(st.floats(-2.0, 2.0), min_size=6, max_size=6).map(np.array)


@settings(max_examples=400)
@given(q=configurations, v=velocities, lam=st.one_of(st.just(0.0), st.floats(1e-4, 0.2)))
def test_dls_solution_satisfies_the_normal_equations_and_the_dls_bound(q, v, lam):
    J = kinematics(q).J
    qdot, _, ok = dls_solve(J, v, lam**2)
    sigma = np.linalg.svd(J, compute_uv=False)
    if lam == 0.0 and sigma[-1] < 1e-6:
        return  # the plain inverse is undefined at a singularity (the cycle's fallback handles it)
    assert ok
    residual = (J.T @ J + lam**2 * np.eye(6)) @ qdot - J.T @ v
    scale = np.linalg.norm(J.T @ v) + (sigma[0] ** 2 + lam**2) * np.linalg.norm(qdot)
    assert np.linalg.norm(residual) <= 1e-9 * max(scale, 1e-12)
    if lam > 0:
        assert np.linalg.norm(qdot) <= np.linalg.norm(v) / (2 * lam) * (1 + 1e-9)


@settings(max_examples=300)
@given(q=configurations, v=velocities)
def test_undamped_dls_is_the_inverse_when_well_conditioned(q, v):
    J = kinematics(q).J
    if np.linalg.svd(J, compute_uv=False)[-1] < 0.05:
        return
    qdot, _, _ = dls_solve(J, v, 0.0)
    np.testing.assert_allclose(qdot, np.linalg.solve(J, v), rtol=1e-9, atol=1e-9)


@settings(max_examples=300)
@given(q=configurations, v=velocities, lam=st.one_of(st.just(0.0), st.floats(1e-4, 0.2)))
def test_weighted_solution_with_unit_weight_is_the_unweighted_one(q, v, lam):
    k = kinematics(q)
    n = wrist_normal(k.J)
    np.testing.assert_array_equal(weighting_matrix(n, 1.0), np.eye(6))
    Jt, vt = np.ascontiguousarray(k.J.copy()), np.array(v, dtype=float)
    weight_rows(n, 1.0, Jt)
    weight_rows(n, 1.0, vt)
    if lam == 0.0 and np.linalg.svd(k.J, compute_uv=False)[-1] < 1e-6:
        return
    np.testing.assert_allclose(dls_solve(Jt, vt, lam**2)[0], dls_solve(k.J, v, lam**2)[0], rtol=1e-12, atol=1e-12)
