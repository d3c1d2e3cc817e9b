"""Deterministic object paths in the table frame (pure numpy).

Time t is trial time: t = 0 is the first observation. A carrier that ramps up from rest does so during
t ∈ [−ramp, 0], so at t = 0 the object is at the path's start point moving at full speed. Every method takes a
scalar or an array of times and returns arrays with a trailing axis of 2 for (x, y).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from dgrasp import registry
from dgrasp.motion.arrays import clip, times
from dgrasp.motion.profiles import Profile, drawn, make_profile


@dataclass(frozen=True)
class SpeedProfile:
    """Speed along the path: a cosine ramp from rest over [−ramp, 0] up to `speed` (m/s), then the run profile
    (dgrasp.motion.profiles; None: constant `speed`).

    `distance(t)` is the arc length travelled since t = 0 (negative before it); the ramp starts at
    distance −speed·ramp/2.
    """

    speed: float
    ramp: float = 0.0
    run: Profile | None = None

    @property
    def start_time(self) -> float:
        return -self.ramp

    @property
    def first_change(self) -> float:
        """When the speed first departs from `speed` after t = 0 (s); NaN if it never does."""
        return math.nan if self.run is None else self.run.first_change

    def speed_at(self, t):
        t = times(t)
        if self.run is not None:
            out = np.where(t < 0, self._ramp_speed(t), self.run.speed(t))
            return out if t.ndim else float(out)
        if self.ramp <= 0:
            return np.where(t >= 0, self.speed, 0.0) if t.ndim else float(self.speed if t >= 0 else 0.0)
        return self._ramp_speed(t)

    def _ramp_speed(self, t):
        if self.ramp <= 0:
            return np.where(t >= 0, self.speed, 0.0)
        u = clip((t + self.ramp) / self.ramp, 0.0, 1.0)
        return self.speed * 0.5 * (1.0 - np.cos(np.pi * u))

    def distance(self, t):
        t = times(t)
        after = self.speed * np.maximum(t, 0.0) if self.run is None else self.run.distance(t)
        if self.ramp <= 0:
            return after if t.ndim else float(after)
        tau = clip(t + self.ramp, 0.0, self.ramp)
        in_ramp = 0.5 * self.speed * (tau - self.ramp / np.pi * np.sin(np.pi * tau / self.ramp))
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


def unit(degrees: float) -> np.ndarray:
    """The unit vector at `degrees` from +x towards +y; exact at multiples of 90°."""
    exact = {0: (1.0, 0.0), 90: (0.0, 1.0), 180: (-1.0, 0.0), 270: (0.0, -1.0)}
    if float(degrees) % 90 == 0:
        return np.array(exact[int(float(degrees) % 360)])
    a = math.radians(degrees)
    return np.array([math.cos(a), math.sin(a)])


@dataclass(frozen=True)
class BeltPose:
    """Where a straight belt lies: the object's start (x, y) at t = 0 (m), the unit direction of motion, and the
    unit sway axis of a sinusoid (across the belt, away from the robot). `distance` and `angle` (m, degrees) are the
    drawn pose of `path.pose` (the centre line's distance from the robot base and the polar angle of its closest
    point), NaN for a belt placed by path.x / path.angle."""

    start: np.ndarray
    axis: np.ndarray
    sway: np.ndarray
    distance: float = math.nan
    angle: float = math.nan

    @property
    def heading(self) -> float:
        """The direction of motion (degrees from +x towards +y)."""
        return math.degrees(math.atan2(self.axis[1], self.axis[0]))


def away_normal(axis: np.ndarray) -> np.ndarray:
    """The unit normal of a belt direction that points away from the robot (+x; +y for a belt along x)."""
    n = np.array([-axis[1], axis[0]])
    return n if (n[0] > 1e-12 or (abs(n[0]) <= 1e-12 and n[1] > 0)) else -n


def belt_pose(spec_path, rng: np.random.Generator | None = None, base=None) -> BeltPose:
    """The pose of a linear or sinusoidal path. Default: along ±y at path.x from path.start_y (today's belt);
    path.angle: turned to that direction about (path.x, 0), the start path.start_distance upstream of it;
    path.pose: Akinola et al.'s placement, the centre line `distance` from the robot base `base` (x, y) with its
    closest point at polar angle `angle`, running counter-clockwise around the base for direction +1 — distance,
    then angle, drawn from `rng` when they are ranges."""
    pose = getattr(spec_path, "pose", None)
    if pose is not None:
        if base is None:
            raise ValueError("path.pose needs the robot base (x, y)")
        d, phi = drawn(pose.distance, rng), drawn(pose.angle, rng)
        radial = unit(phi)
        axis = spec_path.direction * np.array([-radial[1], radial[0]])
        centre = np.asarray(base, dtype=float) + d * radial
        return BeltPose(centre - spec_path.start_distance * axis, axis, radial, d, phi)
    if spec_path.angle is None:
        return BeltPose(np.array([spec_path.x, spec_path.y0]), np.array([0.0, float(spec_path.direction)]), unit(0))
    axis = unit(spec_path.angle)
    start = np.array([spec_path.x, 0.0]) - spec_path.start_distance * axis
    return BeltPose(start, axis, away_normal(axis))


class LinearPath(Path):
    """A straight belt: from `pose.start` along `pose.axis` (a y belt at x from start_y along ±y by default)."""

    def __init__(self, pose: BeltPose, profile: SpeedProfile, offset: float = 0.0):
        super().__init__(profile, offset)
        self.pose = pose
        self.origin, self.axis = np.asarray(pose.start, dtype=float), np.asarray(pose.axis, dtype=float)

    def point(self, s):
        s = np.asarray(s, dtype=float)[..., None]
        return self.origin + s * self.axis

    def tangent(self, s):
        s = np.asarray(s, dtype=float)
        return np.broadcast_to(self.axis, (*s.shape, 2)).copy()


class SinusoidalPath(LinearPath):
    """Along the belt at the profile's speed while swaying across it: start + s·axis + A·sin(2π f · s / speed)·sway.

    At constant speed on today's y belt this is x(t) = x0 + A sin(2π f t); `speed` is the along-belt speed, so the
    tangential speed is higher where the sway is fastest. Arc length s here is the distance along the belt; the
    sway is fixed in space, so a change of speed changes how often it sways per second.
    """

    def __init__(self, pose: BeltPose, amplitude: float, frequency: float, profile: SpeedProfile, offset=0.0):
        super().__init__(pose, profile, offset)
        self.sway = np.asarray(pose.sway, dtype=float)
        self.amplitude, self.frequency = float(amplitude), float(frequency)
        self.wavenumber = 2 * np.pi * self.frequency / profile.speed  # rad per metre along the belt

    def point(self, s):
        s = np.asarray(s, dtype=float)
        lateral = (self.amplitude * np.sin(self.wavenumber * s))[..., None]
        return self.origin + s[..., None] * self.axis + lateral * self.sway

    def tangent(self, s):
        s = np.asarray(s, dtype=float)
        lateral = (self.amplitude * self.wavenumber * np.cos(self.wavenumber * s))[..., None]
        return self.axis + lateral * self.sway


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


class StaticPath(Path):
    """An object at rest at `position` (x, y) (m); its heading is +x (the way it is laid down)."""

    def __init__(self, position, profile: SpeedProfile, offset: float = 0.0):
        super().__init__(profile, offset)
        self.rest = np.asarray(position, dtype=float)

    def point(self, s):
        s = np.asarray(s, dtype=float)
        return np.broadcast_to(self.rest, (*s.shape, 2)).copy()

    def tangent(self, s):
        s = np.asarray(s, dtype=float)
        return np.broadcast_to(np.array([1.0, 0.0]), (*s.shape, 2)).copy()


def static_path(spec_path, rng: np.random.Generator | None, offset: float = 0.0, base=None) -> StaticPath:
    """The resting object of a `static` path: at path.position, moved within ±path.spread on x then y by `rng`."""
    position = np.asarray(spec_path.position, dtype=float)
    if spec_path.spread > 0 and rng is not None:
        position = position + rng.uniform(-spec_path.spread, spec_path.spread, 2)
    return StaticPath(position, SpeedProfile(0.0, spec_path.ramp), offset)


def path_omega(spec_path) -> float:
    """The angular frequency of a configured path (rad/s): speed/radius, 2π·frequency, or 0 for a line."""
    if spec_path.type == "circular":
        return spec_path.speed / spec_path.radius
    if spec_path.type == "sinusoidal":
        return 2 * np.pi * spec_path.frequency
    return 0.0


def speed_profile(spec_path, rng: np.random.Generator | None) -> SpeedProfile:
    """The path's speed over time: the ramp to path.speed, then path.profile (its draws from `rng`)."""
    shape = spec_path.profile
    run = None if shape.type == "constant" else make_profile(shape, spec_path.speed, rng)
    return SpeedProfile(spec_path.speed, spec_path.ramp, run)


def linear_path(spec_path, rng: np.random.Generator | None, offset: float = 0.0, base=None) -> LinearPath:
    """A `linear` path: the belt's pose (drawn first), then its speed profile."""
    pose = belt_pose(spec_path, rng, base)
    return LinearPath(pose, speed_profile(spec_path, rng), offset)


def sinusoidal_path(spec_path, rng: np.random.Generator | None, offset: float = 0.0, base=None) -> SinusoidalPath:
    """A `sinusoidal` path: the belt's pose (drawn first), then its speed profile."""
    pose = belt_pose(spec_path, rng, base)
    profile = speed_profile(spec_path, rng)
    return SinusoidalPath(pose, spec_path.amplitude, spec_path.frequency, profile, offset)


def circular_path(spec_path, rng: np.random.Generator | None, offset: float = 0.0, base=None) -> CircularPath:
    """A `circular` path: a turntable about path.center (degrees become radians here)."""
    angle = np.radians(spec_path.start_angle)
    profile = speed_profile(spec_path, rng)
    return CircularPath(spec_path.center, spec_path.radius, angle, spec_path.direction, profile, offset)


def from_spec(spec_path, offset: float = 0.0, rng: np.random.Generator | None = None, base=None) -> Path:
    """Build a Path from a spec's `path` section, by the builder the registry names for path.type.

    `rng` draws what the spec leaves to chance, in a fixed order: the belt's pose (distance, then angle), then the
    profile's (a step's time, the random profile's changes); without it ranges take their midpoints and the random
    profile stays at its nominal speed. `base` is the robot base (x, y) in the table frame, for path.pose.
    """
    return registry.load("path", spec_path.type)(spec_path, rng, offset, base)
