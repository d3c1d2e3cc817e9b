"""Time: synchronised trapezoidal joint trajectories, the gripper's close time, and the t_pose(y) table (pure numpy)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Trapezoid:
    """A joint-space polyline through waypoints, travelled with one trapezoidal profile σ(t) from 0 to 1.

    q(σ) is piecewise linear between waypoints, with knots at the cumulative joint-space chord length; two
    waypoints make a straight joint-space line. All joints start, cruise and stop together. The profile is the
    fastest for which every joint on every segment stays within its velocity limit (rad/s) and acceleration limit
    (rad/s²). `duration` (s) is known before the motion runs: it is the estimate the planner uses.
    """

    waypoints: np.ndarray
    knots: np.ndarray
    duration: float
    t_acc: float

    @classmethod
    def plan(cls, waypoints, v_max: Sequence[float], a_max: Sequence[float]) -> Trapezoid:
        """Plan through `waypoints` (n+1, dof); a pair (q0, q1) plans a straight joint-space move."""
        w = np.atleast_2d(np.asarray(waypoints, dtype=float))
        chords = np.linalg.norm(np.diff(w, axis=0), axis=1)
        total = float(chords.sum())
        if total < 1e-12:
            return cls(w, np.linspace(0.0, 1.0, len(w)), 0.0, 0.0)
        knots = np.concatenate([[0.0], np.cumsum(chords) / total])
        span = np.diff(knots)
        keep = span > 0
        slope = np.abs(np.diff(w, axis=0)[keep] / span[keep, None]).max(axis=0)  # max |dq/dσ| per joint
        moving = slope > 1e-12
        s_vel = np.min(np.asarray(v_max, dtype=float)[moving] / slope[moving])  # peak dσ/dt
        s_acc = np.min(np.asarray(a_max, dtype=float)[moving] / slope[moving])  # peak d²σ/dt²
        if s_vel**2 / s_acc < 1.0:
            t_acc = s_vel / s_acc
            duration = 1.0 / s_vel + t_acc
        else:
            t_acc = float(np.sqrt(1.0 / s_acc))
            duration = 2.0 * t_acc
        return cls(w, knots, float(duration), float(t_acc))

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
        k = np.clip(np.searchsorted(self.knots, s, side="right") - 1, 0, len(self.knots) - 2)
        span = self.knots[k + 1] - self.knots[k]
        frac = np.where(span > 0, (s - self.knots[k]) / np.where(span > 0, span, 1.0), 1.0)
        dq = self.waypoints[k + 1] - self.waypoints[k]
        q = self.waypoints[k] + frac[..., None] * dq
        slope = dq / np.where(span > 0, span, 1.0)[..., None]
        return q, slope * sd[..., None]

    def joint_distance(self) -> float:
        """Total joint-space path length (rad, Euclidean over joints)."""
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())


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
