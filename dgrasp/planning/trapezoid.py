"""Time: synchronised trapezoidal joint trajectories, the gripper's close time, and the t_pose(y) table (pure numpy)."""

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


@dataclass(frozen=True)
class TPoseTable:
    """t_pose(y): measured move time from the pre-grasp pose to a grasp at (x_pregrasp, y), in seconds.

    Linear interpolation between measured points; NaN (unreachable) outside the measured range or next to an
    unreachable point — never extrapolated.
    """

    y: np.ndarray
    t_pose: np.ndarray
    key: dict

    @classmethod
    def from_points(cls, y: Sequence[float], t_pose: Sequence[float], key: dict | None = None) -> TPoseTable:
        y, t = np.asarray(y, dtype=float), np.asarray(t_pose, dtype=float)
        order = np.argsort(y)
        return cls(y[order], t[order], dict(key or {}))

    def __call__(self, y):
        y = np.asarray(y, dtype=float)
        i = np.clip(np.searchsorted(self.y, y), 1, len(self.y) - 1)
        y0, y1 = self.y[i - 1], self.y[i]
        t0, t1 = self.t_pose[i - 1], self.t_pose[i]
        w = np.where(y1 > y0, (y - y0) / np.where(y1 > y0, y1 - y0, 1.0), 0.0)
        out = np.where(w <= 0, t0, np.where(w >= 1, t1, t0 + w * (t1 - t0)))
        outside = (y < self.y[0]) | (y > self.y[-1]) | ~np.isfinite(y)
        out = np.where(outside, np.nan, out)
        return float(out) if out.ndim == 0 else out

    @property
    def reachable_range(self) -> tuple[float, float]:
        ok = np.isfinite(self.t_pose)
        return (float(self.y[ok].min()), float(self.y[ok].max())) if ok.any() else (np.nan, np.nan)

    def at(self, points, yaws=None):
        """t_pose at (x, y) points (N, 2): the table along the pre-grasp line reads y only (and no yaw)."""
        return self(np.asarray(points, dtype=float)[..., 1])


@dataclass(frozen=True)
class TPosePlane:
    """t_pose(x, y, yaw): the move time from the pre-grasp pose to a grasp at (x, y) with the fingers closing across
    `yaw`, over the table plane (s).

    A grid of x (nx,), y (ny,) and grasp yaws (nk,) evenly spaced over [0, π) — a yaw and the yaw half a turn away
    are the same grasp of a parallel gripper — with t (nx, ny, nk), NaN where unreachable. Lookup is trilinear,
    periodic in yaw; NaN outside the grid or next to an unreachable point, never extrapolated.
    """

    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    t: np.ndarray
    key: dict

    def at(self, points, yaws) -> np.ndarray:
        """t_pose (s) at points (N, 2) with grasp yaws (N,) (rad, any angle)."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        k = np.mod(np.asarray(yaws, dtype=float), np.pi) / (np.pi / len(self.yaw))
        ix, wx, okx = _cell(self.x, p[:, 0])
        iy, wy, oky = _cell(self.y, p[:, 1])
        k0 = np.floor(k).astype(int) % len(self.yaw)
        wk = k - np.floor(k)
        out = np.zeros(len(p))
        for dx, fx in ((0, 1 - wx), (1, wx)):
            for dy, fy in ((0, 1 - wy), (1, wy)):
                for dk, fk in ((0, 1 - wk), (1, wk)):
                    out = out + fx * fy * fk * self.t[ix + dx, iy + dy, (k0 + dk) % len(self.yaw)]
        return np.where(okx & oky & np.isfinite(k), out, np.nan)

    def __call__(self, y):
        """Along the pre-grasp line x = key['pregrasp'][0] at the sweep's yaw, as TPoseTable reads."""
        y = np.asarray(y, dtype=float)
        x = np.full(y.shape, float(self.key.get("pregrasp", [self.x.mean()])[0]))
        out = self.at(np.stack([x.ravel(), y.ravel()], -1), np.full(y.size, float(self.key.get("yaw", 0.0))))
        return float(out[0]) if y.ndim == 0 else out.reshape(y.shape)

    @property
    def reachable(self) -> float:
        """Share of the grid's points that are reachable."""
        return float(np.isfinite(self.t).mean())


def _cell(grid: np.ndarray, v: np.ndarray):
    """The cell index i (grid[i] <= v <= grid[i + 1]), the weight of grid[i + 1], and whether v is on the grid."""
    inside = (v >= grid[0]) & (v <= grid[-1]) & np.isfinite(v)
    i = np.clip(np.searchsorted(grid, np.where(inside, v, grid[0]), side="right") - 1, 0, len(grid) - 2)
    w = np.where(inside, (v - grid[i]) / (grid[i + 1] - grid[i]), 0.0)
    return i, w, inside
