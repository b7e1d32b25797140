"""Cholesky factorisation and solves of the damped normal matrix (paper eqs. 28-30).

``M = J^T J + lambda^2 I = G^T G`` with G upper triangular, then ``M x = b`` by
two triangular solves.  One matrix (shape (6, 6)) goes straight to LAPACK's
``dpotrf``/``dpotrs`` (the same algorithms the paper cites from Golub and Van
Loan, under a microsecond each); a batch (shape (N, 6, 6)) is factored by
numpy and solved by forward and back substitution vectorised over the batch.
Both paths give the same numbers to rounding.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack


def cholesky_upper(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Upper Cholesky factor G of symmetric ``M`` (..., n, n), ``M = G^T G``.

    Returns ``(G, ok)``; ``ok`` (shape ``M.shape[:-2]``) is False where ``M`` is
    not numerically positive definite, and G is then the identity there, so
    callers can keep going and repair those entries.
    """
    M = np.asarray(M, dtype=float)
    if M.ndim == 2:
        G, info = lapack.dpotrf(M, lower=0, clean=1)
        if info != 0:
            return np.eye(M.shape[0]), np.array(False)
        return G, np.array(True)
    try:
        L = np.linalg.cholesky(M)
        return np.swapaxes(L, -1, -2), np.ones(M.shape[:-2], dtype=bool)
    except np.linalg.LinAlgError:
        flat = M.reshape(-1, *M.shape[-2:])
        G = np.empty_like(flat)
        ok = np.empty(flat.shape[0], dtype=bool)
        for i, Mi in enumerate(flat):
            G[i], ok[i] = cholesky_upper(Mi)
        return G.reshape(M.shape), ok.reshape(M.shape[:-2])


def cholesky_solve(G: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve ``G^T G x = b`` for x, G upper triangular (..., n, n), b (..., n) or (..., n, k)."""
    G = np.asarray(G, dtype=float)
    b = np.asarray(b, dtype=float)
    if G.ndim == 2:
        x, _ = lapack.dpotrs(G, b, lower=0)
        return x
    vector = b.ndim == G.ndim - 1
    y = np.array(b[..., None] if vector else b, dtype=float)
    n = G.shape[-1]
    for i in range(n):  # forward substitution with G^T (lower triangular)
        y[..., i, :] -= np.einsum("...j,...jk->...k", G[..., :i, i], y[..., :i, :])
        y[..., i, :] /= G[..., i, i, None]
    for i in reversed(range(n)):  # back substitution with G
        y[..., i, :] -= np.einsum("...j,...jk->...k", G[..., i, i + 1 :], y[..., i + 1 :, :])
        y[..., i, :] /= G[..., i, i, None]
    return y[..., 0] if vector else y
