"""Joystick-style end-effector velocity commands turned into a desired motion (pure functions).

An operator commands a twist ``v = [pdot; omega]`` (base frame).  The desired
pose is its integral, ``p_d <- p_d + T pdot`` and ``R_d <- exp(T [omega]x) R_d``,
held on a leash: it may lead the measured pose by at most ``max_lead_m`` and
``max_lead_rad``, so that where the arm cannot follow (a singularity, a joint
limit) the desired pose waits instead of running away, and the feedback
correction never sees more than the leash's error.
"""

from __future__ import annotations

import numpy as np


def _skew(w: np.ndarray) -> np.ndarray:
    wx, wy, wz = w
    return np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])


def rotation_from_vector(phi: np.ndarray) -> np.ndarray:
    """``exp([phi]x)``: rotation by ``|phi|`` [rad] about ``phi / |phi|`` (Rodrigues)."""
    phi = np.asarray(phi, dtype=float)
    angle = float(np.linalg.norm(phi))
    if angle < 1e-12:
        return np.eye(3) + _skew(phi)
    K = _skew(phi / angle)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def rotation_to_vector(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rotation_from_vector` for angles below pi [rad]."""
    R = np.asarray(R, dtype=float)
    axis_sin = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = float(np.linalg.norm(axis_sin))
    c = float(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))
    angle = np.arctan2(s, c)
    if s < 1e-12:
        return axis_sin  # angle ~ 0 (angles near pi do not occur on the leash)
    return axis_sin * (angle / s)


def clamp_twist(v: np.ndarray, max_linear_m_s: float, max_angular_rad_s: float) -> np.ndarray:
    """Scale the linear and angular parts of ``v`` down to their speed limits; non-finite -> zero."""
    v = np.asarray(v, dtype=float)
    if not np.all(np.isfinite(v)):
        return np.zeros(6)
    out = v.copy()
    for part, limit in ((slice(0, 3), max_linear_m_s), (slice(3, 6), max_angular_rad_s)):
        norm = float(np.linalg.norm(v[part]))
        if norm > limit:
            out[part] *= limit / norm
    return out


def integrate_pose(p_m: np.ndarray, R: np.ndarray, v: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Move the pose ``(p, R)`` by twist ``v`` for ``dt_s`` seconds (angular velocity in the base frame)."""
    v = np.asarray(v, dtype=float)
    return np.asarray(p_m, dtype=float) + dt_s * v[:3], rotation_from_vector(dt_s * v[3:]) @ R


def limit_lead(
    p_d_m: np.ndarray, R_d: np.ndarray, p_m: np.ndarray, R: np.ndarray, max_lead_m: float, max_lead_rad: float
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Pull the desired pose back to within the leash of the measured pose ``(p, R)``.

    Returns ``(p_d, R_d, pulled)``; ``pulled`` is True when the leash acted.
    """
    p_d = np.asarray(p_d_m, dtype=float)
    lead = p_d - p_m
    distance = float(np.linalg.norm(lead))
    pulled = False
    if distance > max_lead_m:
        p_d = p_m + lead * (max_lead_m / distance)
        pulled = True
    phi = rotation_to_vector(R_d @ np.asarray(R).T)  # rotation taking R to R_d, base frame
    angle = float(np.linalg.norm(phi))
    if angle > max_lead_rad:
        R_d = rotation_from_vector(phi * (max_lead_rad / angle)) @ R
        pulled = True
    return p_d, R_d, pulled
