"""On-line estimates of the two smallest singular values (paper eqs. 11-17, 31-33, ``docs/method.md`` section 4).

One step of inverse iteration per cycle on ``M = Jt^T Jt + lambda^2 I``, reusing
the Cholesky factor ``G`` of the DLS solve:

* sigma6 (eqs. 11-13): solve ``M x = v6_hat``; ``sigma6_hat^2 = 1/||x|| - lambda^2``,
  ``v6_hat <- x / ||x||``;
* sigma5 (eqs. 14-17, computed as eqs. 31-33): solve ``M z = v5_hat`` and deflate the
  v6 direction, ``x5 = z - (v6_hat . z) v6_hat``; ``sigma5_hat^2 = 1/||x5|| - lambda^2``,
  ``v5_hat <- x5 / ||x5||``;
* a crossing, ``sigma5_hat < sigma6_hat``, swaps the two estimates and their vectors.

For a redundant arm (n > 6) ``M`` is the task-space ``Jt Jt^T + lambda^2 I`` (6 x 6) and
the vectors are the output singular vectors ``u5_hat``, ``u6_hat``; the steps are the same.

The estimate is the vector ``[sigma5_hat, sigma6_hat, v5_hat (m), v6_hat (m)]``
(:mod:`irb_drake.control.layout`); the estimates start from a full SVD
(:func:`estimate_from_svd`).
"""

from __future__ import annotations

from typing import NamedTuple

import cython
import numpy as np
from cython.cimports.irb_drake.control import layout as L
from cython.cimports.irb_drake.control.linalg import cholesky_solve, copy_into
from cython.cimports.irb_drake.control.svd import jacobi_svd
from cython.cimports.irb_drake.libm import sqrt

from irb_drake.control import layout


def _normalised(x, lambda2, v_out):
    """``v_out = x / ||x||``; returns ``sqrt(max(1/||x|| - lambda^2, 0))`` (eqs. 12-13, 16-17)."""
    i: cython.Py_ssize_t
    norm = 0.0
    for i in range(x.shape[0]):
        norm += x[i] * x[i]
    norm = sqrt(norm)
    for i in range(x.shape[0]):
        v_out[i] = x[i] / norm
    return sqrt(max(1.0 / norm - lambda2, 0.0))


def estimate_step(G, est, lambda2, track_sigma5, est_out, work):
    """One inverse-iteration step of the estimate ``est`` into ``est_out``; True on a crossing (swap).

    Without ``track_sigma5`` (sigma6 only, eqs. 11-13) sigma5 and v5 stay as they were and no crossing
    is seen: after one, sigma6_hat follows the singular value that is now sigma5.  ``work`` (4, >= m) is
    work space; ``est_out`` may be ``est``.
    """
    i: cython.Py_ssize_t
    n = G.shape[0]
    a = L.field_start(L.V5, L.ESTIMATE_FIXED_SIZE, n)
    b = L.field_start(L.V6, L.ESTIMATE_FIXED_SIZE, n)
    x: cython.double[:] = work[0, :n]
    v6: cython.double[:] = work[1, :n]
    z: cython.double[:] = work[2, :n]
    v5: cython.double[:] = work[3, :n]
    cholesky_solve(G, est[b : b + n], x)
    sigma6 = _normalised(x, lambda2, v6)
    sigma5 = est[L.SIGMA5]
    copy_into(v5, est[a : a + n])
    crossed: cython.bint = False
    if track_sigma5:
        cholesky_solve(G, est[a : a + n], z)
        dot = 0.0
        for i in range(n):
            dot += v6[i] * z[i]
        for i in range(n):
            z[i] -= dot * v6[i]
        sigma5 = _normalised(z, lambda2, v5)
        crossed = sigma5 < sigma6
    est_out[L.SIGMA5] = sigma6 if crossed else sigma5
    est_out[L.SIGMA6] = sigma5 if crossed else sigma6
    copy_into(est_out[a : a + n], v6 if crossed else v5)
    copy_into(est_out[b : b + n], v5 if crossed else v6)
    return crossed


def estimate_from_svd(J, est_out, work):
    """The exact two smallest singular values of ``J`` (6, n) and their vectors, from a full SVD
    (:func:`irb_drake.control.svd.jacobi_svd`), into ``est_out``.

    The input vectors ``v`` for n <= 6 (the joint-space form), the output vectors ``u`` for n > 6
    (the task-space form; :func:`irb_drake.control.layout.solve_size`).  ``work`` (3, D, D) with
    ``D >= max(6, n)`` is work space.
    """
    _svd_estimate(J, est_out, est_out[0:0], work)


def estimate_and_direction_from_svd(J, est_out, u6_out, work):
    """:func:`estimate_from_svd`, and from the same SVD the output singular vector ``u6`` (6,) of the smallest
    singular value into ``u6_out`` (zero where that singular value is zero to the last bit)."""
    _svd_estimate(J, est_out, u6_out, work)


def _svd_estimate(J, est_out, u6_out, work):
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    rows, n = J.shape[0], J.shape[1]
    m = min(rows, n)
    s: cython.double[:] = work[2, 0, :m]
    V: cython.double[:, :] = work[1, :m, :m]
    columns: cython.double[:, :]
    if n <= rows:  # J = U S V^T: the input vectors are V's columns
        columns = work[0, :rows, :n]
        jacobi_svd(J, columns, V, s, True)
    else:  # J^T = V S U^T: the Jacobi SVD of J^T gives J's output vectors as its V
        columns = work[0, :n, :rows]
        for i in range(rows):
            for j in range(n):
                columns[j, i] = J[i, j]
        jacobi_svd(columns, columns, V, s, True)
    a = L.field_start(L.V5, L.ESTIMATE_FIXED_SIZE, m)
    b = L.field_start(L.V6, L.ESTIMATE_FIXED_SIZE, m)
    est_out[L.SIGMA5] = s[m - 2]
    est_out[L.SIGMA6] = s[m - 1]
    for i in range(m):
        est_out[a + i] = V[i, m - 2]
        est_out[b + i] = V[i, m - 1]
    if u6_out.shape[0] == 0:
        return
    if n > rows:
        copy_into(u6_out, est_out[b : b + m])
        return
    for i in range(rows):  # column m - 1 of J V is s6 u6
        u6_out[i] = columns[i, m - 1] / s[m - 1] if s[m - 1] > 0.0 else 0.0


class SingularValueEstimate(NamedTuple):
    """A view of the estimate vector (:data:`irb_drake.control.layout.ESTIMATE_FIELDS`): the two smallest
    singular values and their vectors."""

    sigma5: float
    sigma6: float
    v5: np.ndarray  # (n,)
    v6: np.ndarray  # (n,)

    def as_vector(self) -> np.ndarray:
        """The estimate vector."""
        m = len(self.v5)
        x = np.empty(layout.estimate_size(m))
        for name, part in layout.estimate_slices(m).items():
            x[part] = getattr(self, name)
        return x

    @classmethod
    def from_vector(cls, x: np.ndarray) -> SingularValueEstimate:
        """Inverse of :meth:`as_vector`."""
        x = np.asarray(x, dtype=float)
        m = (x.shape[-1] - layout.ESTIMATE_FIXED_SIZE) // 2  # two vectors of m: the size of an arm of m joints
        fields = {name: x[part].copy() for name, part in layout.estimate_slices(m).items()}
        return cls(
            sigma5=float(fields["sigma5"][0]), sigma6=float(fields["sigma6"][0]), v5=fields["v5"], v6=fields["v6"]
        )
