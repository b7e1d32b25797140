"""Selectively damped least squares (Buss and Kim 2005).

S. R. Buss, J.-S. Kim, "Selectively damped least squares for inverse
kinematics", Journal of Graphics Tools 10(3), 37-49, 2005.  Each singular
component of the step gets its own bound on the joint change it may cause,
from how far the joints must move for that component to move the end effector:

* ``alpha_i = u_i . e`` with ``e = T v`` the task step of this period;
* ``N_i = sum_l ||u_i^(l)||`` over the task blocks l (here two: translation
  and rotation, as two "end effectors"), and
  ``M_i = sigma_i^-1 sum_j |v_ji| sum_l ||J_j^(l)||``;
* ``gamma_i = min(1, N_i / M_i) gamma_max``,
  ``phi_i = clamp(sigma_i^-1 alpha_i v_i, gamma_i)``;
* ``dq = clamp(sum_i phi_i, gamma_max)``,

where ``clamp(w, d)`` scales w down so that its largest component is at most d.
``gamma_max`` is the largest joint change per step: here the fastest joint's
speed limit times T (Buss and Kim use pi/4 per iteration of an offline solver).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from irb_drake.io.parameters import IKParameters
from irb_drake.model.kinematics import jacobian
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000
from irb_drake.schemes.catalog import CatalogEntry, velocity_law_controller

GAMMA_MAX_RAD = float(IRB2000.speed_limits.max() * CONTROL_PERIOD_S)
BLOCKS = (slice(0, 3), slice(3, 6))


def clamp_max_abs(w: np.ndarray, d: float) -> np.ndarray:
    """Scale ``w`` so that ``max |w_j| <= d``."""
    largest = float(np.abs(w).max())
    return w if largest <= d else w * (d / largest)


def sdls_velocity(
    q: np.ndarray, v: np.ndarray, *, period_s: float = CONTROL_PERIOD_S, gamma_max: float = GAMMA_MAX_RAD
) -> np.ndarray:
    """Joint velocity of one SDLS step for task velocity ``v`` (module docstring)."""
    J = jacobian(q)
    U, s, Vt = np.linalg.svd(J)
    e = period_s * np.asarray(v, dtype=float)
    rho = sum(np.linalg.norm(J[block], axis=0) for block in BLOCKS)  # sum_l ||J_j^(l)|| per joint
    dq = np.zeros(6)
    for i in range(6):
        if s[i] <= 1e-12 * s[0]:
            continue
        u, vi = U[:, i], Vt[i]
        alpha = u @ e
        N = sum(np.linalg.norm(u[block]) for block in BLOCKS)
        M = np.abs(vi) @ rho / s[i]
        gamma = min(1.0, N / M) * gamma_max
        dq += clamp_max_abs((alpha / s[i]) * vi, gamma)
    return clamp_max_abs(dq, gamma_max) / period_s


def _controller(params: IKParameters) -> LeafSystem:
    return velocity_law_controller("selectively_damped_ls", sdls_velocity, params)


RANK = 40
SCHEMES = (
    CatalogEntry(
        "sdls",
        "selectively damped LS (Buss and Kim 2005)",
        "per-singular-component clamping of the joint step",
        _controller,
    ),
)
