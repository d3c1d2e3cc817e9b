"""The robot base's own motion (its odometry): where its home-relative offset is at trial time t (pure numpy).

Frames: the table frame, z up; the base only translates. Offsets are from the base's home position
(dgrasp.spec.path_section.ROBOT_BASE_XY) in m, velocities in m/s, times in s of trial time (t = 0: first observation).
The base starts from rest, ramps its speed up with a cosine profile whose peak acceleration is `accel` and reaches
`velocity` at t = 0 at `start`; it keeps that velocity, and with `stop_at` brakes the same way to rest at stop_at.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from dgrasp.motion.arrays import clip, times


@dataclass(frozen=True)
class BaseMotion:
    """A translating base: `velocity` (vx, vy) (m/s), `start` (dx, dy) offset at t = 0 (m), peak `accel` of its
    speed ramps (m/s², > 0), `stop_at` the time it comes to rest (s; None: never)."""

    velocity: tuple[float, float] = (0.0, 0.0)
    start: tuple[float, float] = (0.0, 0.0)
    stop_at: float | None = None
    accel: float = 0.5

    @property
    def moves(self) -> bool:
        return any(v != 0.0 for v in self.velocity)

    @functools.cached_property
    def ramp_s(self) -> float:
        """Length of each cosine speed ramp (s): π·|v| / (2·accel), so its peak acceleration is `accel`."""
        return math.pi * math.hypot(*self.velocity) / (2.0 * self.accel)

    @property
    def start_time(self) -> float:
        """When the base leaves rest (s, <= 0)."""
        return -self.ramp_s

    @functools.cached_property
    def brake_time(self) -> float:
        """When braking starts (s; inf without stop_at)."""
        return math.inf if self.stop_at is None else self.stop_at - self.ramp_s

    def travelled(self, t) -> np.ndarray:
        """Distance along the velocity's direction, in units of |v|·s: the time the base would need at full speed
        to cover it (s), from its position at t = 0 (negative before)."""
        t = times(t)
        ramp = self.ramp_s
        if ramp == 0.0:
            return np.zeros_like(t)
        up = clip(t + ramp, 0.0, ramp)  # time into the ramp up
        out = up / 2 - ramp / (2 * math.pi) * np.sin(math.pi * up / ramp) - ramp / 2
        out = out + clip(t, 0.0, self.brake_time)
        if self.stop_at is not None:
            down = clip(t - self.brake_time, 0.0, ramp)
            out = out + down / 2 + ramp / (2 * math.pi) * np.sin(math.pi * down / ramp)
        return out

    def offset(self, t) -> np.ndarray:
        """The base's offset from home (dx, dy) at trial time t (m): shape t.shape + (2,)."""
        s = self.travelled(t)
        return np.asarray(self.start, dtype=float) + s[..., None] * np.asarray(self.velocity, dtype=float)

    def speed_factor(self, t) -> np.ndarray:
        """The base's velocity at t as a share of `velocity` (0 at rest, 1 at full speed)."""
        t = times(t)
        ramp = self.ramp_s
        if ramp == 0.0:
            return np.zeros_like(t)
        up = 0.5 * (1 - np.cos(math.pi * clip((t + ramp) / ramp, 0.0, 1.0)))
        if self.stop_at is None:
            return up
        down = 0.5 * (1 + np.cos(math.pi * clip((t - self.brake_time) / ramp, 0.0, 1.0)))
        return np.where(t < self.brake_time, up, down)

    def velocity_at(self, t) -> np.ndarray:
        """The base's velocity (vx, vy) at trial time t (m/s)."""
        return self.speed_factor(t)[..., None] * np.asarray(self.velocity, dtype=float)

    def at_rest_from(self) -> float:
        """From when on the base stays at rest (s): stop_at, or inf for a base that keeps moving (a base that
        never moves: −inf)."""
        if not self.moves:
            return -math.inf
        return math.inf if self.stop_at is None else float(self.stop_at)


STILL = BaseMotion()


def base_motion(spec) -> BaseMotion:
    """The base motion of a spec's `base` section."""
    b = spec.base
    return BaseMotion(tuple(b.velocity), tuple(b.start), b.stop_at, b.acceleration)
