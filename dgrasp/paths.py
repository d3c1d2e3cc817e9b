"""Deterministic object paths in the table frame (pure numpy).

Time t is trial time: t = 0 is the first observation. A carrier that ramps up from rest does so during
t ∈ [−ramp, 0], so at t = 0 the object is at the path's start point moving at full speed. Every method takes a
scalar or an array of times and returns arrays with a trailing axis of 2 for (x, y).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SpeedProfile:
    """Speed along the path: a cosine ramp from rest over [−ramp, 0], then constant `speed` (m/s).

    `distance(t)` is the arc length travelled since t = 0 (negative before it); the ramp starts at
    distance −speed·ramp/2.
    """

    speed: float
    ramp: float = 0.0

    @property
    def start_time(self) -> float:
        return -self.ramp

    def speed_at(self, t):
        t = np.asarray(t, dtype=float)
        if self.ramp <= 0:
            return np.where(t >= 0, self.speed, 0.0) if t.ndim else float(self.speed if t >= 0 else 0.0)
        u = np.clip((t + self.ramp) / self.ramp, 0.0, 1.0)
        return self.speed * 0.5 * (1.0 - np.cos(np.pi * u))

    def distance(self, t):
        t = np.asarray(t, dtype=float)
        if self.ramp <= 0:
            return self.speed * np.maximum(t, 0.0) if t.ndim else float(self.speed * max(float(t), 0.0))
        tau = np.clip(t + self.ramp, 0.0, self.ramp)
        in_ramp = 0.5 * self.speed * (tau - self.ramp / np.pi * np.sin(np.pi * tau / self.ramp))
        after = self.speed * np.maximum(t, 0.0)
        return in_ramp - 0.5 * self.speed * self.ramp + after


class Path(ABC):
    """Base class: a curve parameterised by a path distance s, travelled with a SpeedProfile.

    `offset` shifts the start along the path (m), which is how a trial jitters its start.
    """

    def __init__(self, profile: SpeedProfile, offset: float = 0.0):
        self.profile = profile
        self.offset = float(offset)

    @abstractmethod
    def point(self, s):
        """(x, y) at arc length s from the nominal start (m)."""

    @abstractmethod
    def tangent(self, s):
        """d(x, y)/ds at path parameter s; unit length except for the sinusoid, whose s is the y distance."""

    def arc(self, t):
        return self.profile.distance(t) + self.offset

    def position(self, t) -> np.ndarray:
        """Position (x, y) at trial time t (m)."""
        return self.point(self.arc(t))

    def velocity(self, t) -> np.ndarray:
        """Velocity (vx, vy) at trial time t (m/s)."""
        v = np.asarray(self.profile.speed_at(t), dtype=float)
        return self.tangent(self.arc(t)) * v[..., None]

    def heading(self, t):
        """Direction of motion at trial time t, radians from +x towards +y."""
        d = self.tangent(self.arc(t))
        return np.arctan2(d[..., 1], d[..., 0])

    def speed(self, t):
        """Speed along the path at trial time t (m/s)."""
        return self.profile.speed_at(t)


class LinearPath(Path):
    """A belt line at x, from start_y along ±y."""

    def __init__(self, x: float, start_y: float, direction: int, profile: SpeedProfile, offset: float = 0.0):
        super().__init__(profile, offset)
        self.x, self.start_y, self.direction = float(x), float(start_y), int(direction)

    def point(self, s):
        s = np.asarray(s, dtype=float)
        return np.stack([np.full_like(s, self.x), self.start_y + self.direction * s], axis=-1)

    def tangent(self, s):
        s = np.asarray(s, dtype=float)
        return np.stack([np.zeros_like(s), np.full_like(s, float(self.direction))], axis=-1)


class SinusoidalPath(LinearPath):
    """Along ±y at the profile's speed while swaying in x: x = x0 + A·sin(2π f · s / speed).

    At constant speed this is x(t) = x0 + A sin(2π f t); `speed` is the along-belt (y) speed, so the
    tangential speed is higher where the sway is fastest. Arc length s here is the y distance.
    """

    def __init__(
        self,
        x: float,
        start_y: float,
        direction: int,
        amplitude: float,
        frequency: float,
        profile: SpeedProfile,
        offset: float = 0.0,
    ):
        super().__init__(x, start_y, direction, profile, offset)
        self.amplitude, self.frequency = float(amplitude), float(frequency)
        self.wavenumber = 2 * np.pi * self.frequency / profile.speed  # rad per metre along y

    def point(self, s):
        s = np.asarray(s, dtype=float)
        return np.stack(
            [self.x + self.amplitude * np.sin(self.wavenumber * s), self.start_y + self.direction * s],
            axis=-1,
        )

    def tangent(self, s):
        s = np.asarray(s, dtype=float)
        dx = self.amplitude * self.wavenumber * np.cos(self.wavenumber * s)
        return np.stack([dx, np.full_like(s, float(self.direction))], axis=-1)


class CircularPath(Path):
    """A circle of radius r about `center`, from `start_angle` (rad), counter-clockwise for direction +1."""

    def __init__(
        self,
        center: tuple[float, float],
        radius: float,
        start_angle: float,
        direction: int,
        profile: SpeedProfile,
        offset: float = 0.0,
    ):
        super().__init__(profile, offset)
        self.center = np.asarray(center, dtype=float)
        self.radius, self.start_angle, self.direction = float(radius), float(start_angle), int(direction)

    @property
    def omega(self) -> float:
        """Angular rate at full speed (rad/s, signed)."""
        return self.direction * self.profile.speed / self.radius

    def angle(self, s):
        return self.start_angle + self.direction * np.asarray(s, dtype=float) / self.radius

    def point(self, s):
        a = self.angle(s)
        return self.center + self.radius * np.stack([np.cos(a), np.sin(a)], axis=-1)

    def tangent(self, s):
        a = self.angle(s)
        return self.direction * np.stack([-np.sin(a), np.cos(a)], axis=-1)


def path_omega(spec_path) -> float:
    """The angular frequency of a configured path (rad/s): speed/radius, 2π·frequency, or 0 for a line."""
    if spec_path.type == "circular":
        return spec_path.speed / spec_path.radius
    if spec_path.type == "sinusoidal":
        return 2 * np.pi * spec_path.frequency
    return 0.0


def from_spec(spec_path, offset: float = 0.0) -> Path:
    """Build a Path from a spec's `path` section (degrees become radians here)."""
    profile = SpeedProfile(spec_path.speed, spec_path.ramp)
    if spec_path.type == "linear":
        return LinearPath(spec_path.x, spec_path.y0, spec_path.direction, profile, offset)
    if spec_path.type == "sinusoidal":
        return SinusoidalPath(
            spec_path.x,
            spec_path.y0,
            spec_path.direction,
            spec_path.amplitude,
            spec_path.frequency,
            profile,
            offset,
        )
    if spec_path.type == "circular":
        return CircularPath(
            spec_path.center,
            spec_path.radius,
            np.radians(spec_path.start_angle),
            spec_path.direction,
            profile,
            offset,
        )
    raise ValueError(f"unknown path type {spec_path.type!r}")
