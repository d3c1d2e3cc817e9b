"""The planner's move-time tables (pure numpy): t_pose(y) along the pre-grasp line and t_pose(x, y, yaw) over the
table plane, read by interpolation and never extrapolated."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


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
