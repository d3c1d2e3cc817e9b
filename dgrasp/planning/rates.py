"""Differential kinematics (pure numpy): joint velocities for a grasp-frame twist within the joints' limits.

A twist is (vx, vy, vz, ωx, ωy, ωz) in the table frame (m/s, rad/s); J is the grasp frame's Jacobian (6, dof).
"""

from __future__ import annotations

import numpy as np

DAMPING = 0.01  # damped least squares: λ (m, rad)


def weighted_inverse(J: np.ndarray, v_max: np.ndarray, damping: float = DAMPING) -> np.ndarray:
    """The pseudo-inverse that moves each joint in proportion to its velocity limit (least norm of qd / v_max),
    damped: J⁺ = W Jᵀ (J W Jᵀ + λ² I)⁻¹ with W = diag(v_max²). Smooth in J."""
    JW = J * np.asarray(v_max, dtype=float) ** 2  # J W: column j scaled by W_jj
    return JW.T @ np.linalg.inv(JW @ J.T + damping**2 * np.eye(J.shape[0]))


def least_peak_velocity(J: np.ndarray, twist: np.ndarray, v_max: np.ndarray) -> np.ndarray:
    """Joint velocities giving `twist` with the least largest fraction of any joint's limit: the weighted least-norm
    answer plus the null-space motion (one dimension on a 7-joint arm) minimising max |qd_i| / v_i.

    max_i |a_i + α b_i| / v_i is convex and piecewise linear in α, so its minimum is where two of its lines cross:
    every crossing is evaluated.
    """
    v_max = np.asarray(v_max, dtype=float)
    qd0 = weighted_inverse(J, v_max) @ twist
    if J.shape[1] <= J.shape[0]:
        return qd0
    n = np.linalg.svd(J)[2][-1]
    a = np.concatenate([qd0, -qd0]) / np.concatenate([v_max, v_max])
    b = np.concatenate([n, -n]) / np.concatenate([v_max, v_max])
    db, da = b[:, None] - b[None, :], a[None, :] - a[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        alphas = (da / db)[np.abs(db) > 1e-12]
    alphas = np.concatenate([[0.0], alphas[np.isfinite(alphas)]])
    worst = np.max(a[None, :] + alphas[:, None] * b[None, :], axis=1)
    return qd0 + alphas[int(np.argmin(worst))] * n


def nearest_velocity(J, twist, v_max, a_max, qd_now, margin: float = 0.95) -> np.ndarray | None:
    """Joint velocities giving `twist` that differ least from `qd_now` (weighted by the acceleration limits, so
    the acceleration is spent on the task, not on swinging the null space), within `margin` of every velocity
    limit; None when no null-space choice keeps the twist within the limits.

    qd = qd0 + α n: each joint bounds α to an interval; the best α is the unconstrained one clipped into their
    intersection.
    """
    v_max, a_max = np.asarray(v_max, dtype=float), np.asarray(a_max, dtype=float)
    qd0 = weighted_inverse(J, v_max) @ twist
    if J.shape[1] <= J.shape[0]:
        return qd0 if peak_ratio(qd0, v_max) <= margin else None
    n = np.linalg.svd(J)[2][-1]
    wn = 1.0 / a_max**2 * n
    alpha = -float((wn * (qd0 - qd_now)).sum() / (wn * n).sum())
    bound = margin * v_max
    moving = np.abs(n) > 1e-12
    if not moving.all() and (np.abs(qd0[~moving]) > bound[~moving]).any():
        return None
    q0, nm, vm = qd0[moving], n[moving], bound[moving]
    a, b = (-vm - q0) / nm, (vm - q0) / nm
    lo = float(np.minimum(a, b).max()) if len(nm) else -np.inf
    hi = float(np.maximum(a, b).min()) if len(nm) else np.inf
    if lo > hi:
        return None
    return qd0 + min(max(alpha, lo), hi) * n


def peak_ratio(qd: np.ndarray, v_max: np.ndarray) -> float:
    """The largest fraction of its velocity limit any joint moves at."""
    return float(np.max(np.abs(qd) / np.asarray(v_max, dtype=float)))


def limited(qd: np.ndarray, v_max: np.ndarray, margin: float = 0.95) -> np.ndarray:
    """qd scaled down, in the same direction, to at most `margin` of every joint's limit."""
    ratio = peak_ratio(qd, v_max)
    return qd * (margin / ratio) if ratio > margin else qd
