"""Time: synchronised trapezoidal joint trajectories and the gripper's close time (pure numpy)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Trapezoid:
    """A joint-space path through waypoints, travelled with one trapezoidal profile σ(t) from 0 to 1.

    q(σ) is a C¹ piecewise-cubic Hermite curve through the waypoints, with knots at the cumulative joint-space chord
    length and tangents from the neighbouring chords; two waypoints make a straight joint-space line. All joints
    start, cruise and stop together. The profile is the fastest for which, everywhere on the path, every joint stays
    within its velocity limit, |q'(σ)| σ̇ ≤ v_max (rad/s), and its acceleration limit, |q''(σ)| σ̇² + |q'(σ)| |σ̈| ≤
    a_max (rad/s²): the bounds of q' and q'' on each cubic segment are exact, so the promise holds between the
    waypoints too. `duration` (s) is known before the motion runs: it is the estimate the planner uses.
    """

    waypoints: np.ndarray
    knots: np.ndarray
    duration: float
    t_acc: float
    tangents: np.ndarray

    @classmethod
    def plan(cls, waypoints, v_max: Sequence[float], a_max: Sequence[float]) -> Trapezoid:
        """Plan through `waypoints` (n+1, dof); a pair (q0, q1) plans a straight joint-space move."""
        w = np.atleast_2d(np.asarray(waypoints, dtype=float))
        chords = np.linalg.norm(np.diff(w, axis=0), axis=1)
        keep = np.concatenate([[True], chords > 1e-12])
        w = w[keep] if keep.sum() >= 2 else w[[0, -1]]
        chords = np.linalg.norm(np.diff(w, axis=0), axis=1)
        total = float(chords.sum())
        if total < 1e-12:
            return cls(w, np.linspace(0.0, 1.0, len(w)), 0.0, 0.0, np.zeros_like(w))
        knots = np.concatenate([[0.0], np.cumsum(chords) / total])
        tangents = _tangents(w, knots)
        d1, d2 = _derivative_bounds(w, knots, tangents)  # max |dq/dσ|, max |d²q/dσ²| per joint
        v, a = np.asarray(v_max, dtype=float), np.asarray(a_max, dtype=float)
        moving = d1 > 1e-12
        s_vel = float(np.min(v[moving] / d1[moving]))  # peak dσ/dt
        curved = d2 > 1e-12
        if curved.any():  # leave half of each joint's acceleration for the curvature term at the peak rate
            s_vel = min(s_vel, float(np.min(np.sqrt(0.5 * a[curved] / d2[curved]))))
        s_acc = float(np.min((a[moving] - d2[moving] * s_vel**2) / d1[moving]))  # peak d²σ/dt²
        if s_vel**2 / s_acc < 1.0:
            t_acc = s_vel / s_acc
            duration = 1.0 / s_vel + t_acc
        else:
            t_acc = float(np.sqrt(1.0 / s_acc))
            duration = 2.0 * t_acc
        return cls(w, knots, float(duration), float(t_acc), tangents)

    @property
    def q0(self) -> np.ndarray:
        return self.waypoints[0]

    @property
    def q1(self) -> np.ndarray:
        return self.waypoints[-1]

    @property
    def peak_rate(self) -> float:
        """Peak dσ/dt (1/s)."""
        return 0.0 if self.duration == 0 else 1.0 / (self.duration - self.t_acc)

    def profile(self, t):
        """σ(t) and dσ/dt at times t (s); clamped to the end points outside [0, duration]."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        if self.duration == 0:
            return np.ones_like(t), np.zeros_like(t)
        v, ta, T = self.peak_rate, self.t_acc, self.duration
        a = v / ta
        s = np.where(
            t < ta,
            0.5 * a * t**2,
            np.where(t <= T - ta, 0.5 * a * ta**2 + v * (t - ta), 1.0 - 0.5 * a * (T - t) ** 2),
        )
        sd = np.where(t < ta, a * t, np.where(t <= T - ta, v, a * (T - t)))
        return s, sd

    def sample(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (rad) and velocities (rad/s) at time t (s) after the start."""
        s, sd = self.profile(t)
        q, dq = self.path(s)
        return q, dq * sd[..., None]

    def sample_series(self, ts: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """Row i is exactly `sample(ts[i])` for scalar times ts (s): one vectorised path evaluation for a whole
        series (an arm streams one sample per physics step). The profile is evaluated in Python floats, which
        round like numpy's float64 scalars (`t**2` is C pow for both, where an array's `**2` is t*t)."""
        if self.duration == 0:
            q, dq = self.path(np.ones(len(ts)))
            return q, dq * 0.0
        v, ta, T = self.peak_rate, self.t_acc, self.duration
        a = v / ta
        s, sd = [], []
        for t in ts:
            t = min(max(float(t), 0.0), T)
            if t < ta:
                s.append(0.5 * a * t**2)
                sd.append(a * t)
            elif t <= T - ta:
                s.append(0.5 * a * ta**2 + v * (t - ta))
                sd.append(v)
            else:
                s.append(1.0 - 0.5 * a * (T - t) ** 2)
                sd.append(a * (T - t))
        q, dq = self.path(np.array(s))
        return q, dq * np.array(sd)[:, None]

    def path(self, s) -> tuple[np.ndarray, np.ndarray]:
        """q(σ) and dq/dσ at path parameters σ ∈ [0, 1]."""
        s = np.asarray(s, dtype=float)
        k = np.clip(np.searchsorted(self.knots, s, side="right") - 1, 0, len(self.knots) - 2)
        h = self.knots[k + 1] - self.knots[k]
        u = np.clip((s - self.knots[k]) / h, 0.0, 1.0)[..., None]
        p0, p1 = self.waypoints[k], self.waypoints[k + 1]
        m0, m1 = self.tangents[k] * h[..., None], self.tangents[k + 1] * h[..., None]
        h00, h10, h01, h11 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u, -2 * u**3 + 3 * u**2, u**3 - u**2
        q = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1
        d00, d10, d01, d11 = 6 * u**2 - 6 * u, 3 * u**2 - 4 * u + 1, -6 * u**2 + 6 * u, 3 * u**2 - 2 * u
        dq = (d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1) / h[..., None]
        return q, dq

    def joint_distance(self) -> float:
        """Total joint-space length of the waypoint polyline (rad, Euclidean over joints)."""
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())


def _tangents(w: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """dq/dσ at each waypoint: the chord slope at the ends, the knot-weighted mean of the two chords inside."""
    h = np.diff(knots)
    d = np.diff(w, axis=0) / h[:, None]
    m = np.empty_like(w)
    m[0], m[-1] = d[0], d[-1]
    if len(w) > 2:
        m[1:-1] = (h[1:, None] * d[:-1] + h[:-1, None] * d[1:]) / (h[1:] + h[:-1])[:, None]
    return m


def _derivative_bounds(w: np.ndarray, knots: np.ndarray, m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact max |q'(σ)| and |q''(σ)| per joint over the Hermite curve: q' is quadratic and q'' linear on each
    segment, so their extremes are at the segment ends or at the vertex of q'."""
    h = np.diff(knots)[:, None]
    p0, p1, m0, m1 = w[:-1], w[1:], m[:-1] * h, m[1:] * h
    # q(u) = a u³ + b u² + c u + p0 on each segment, u = (σ − σ_k)/h
    a = 2 * p0 + m0 - 2 * p1 + m1
    b = -3 * p0 - 2 * m0 + 3 * p1 - m1
    c = m0
    u_vertex = np.clip(np.where(np.abs(a) > 1e-15, -b / (3 * np.where(np.abs(a) > 1e-15, a, 1.0)), 0.0), 0.0, 1.0)
    d1 = np.maximum.reduce([np.abs(c), np.abs(3 * a + 2 * b + c), np.abs(3 * a * u_vertex**2 + 2 * b * u_vertex + c)])
    d2 = np.maximum(np.abs(2 * b), np.abs(6 * a + 2 * b))
    return (d1 / h).max(axis=0), (d2 / h**2).max(axis=0)


def gripper_close_time(max_opening: float, object_width: float, velocity: float) -> float:
    """t_gripper = (max_opening − object_width) / velocity (s): the time for the fingers to reach the object."""
    return (max_opening - object_width) / velocity
