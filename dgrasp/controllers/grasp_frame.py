"""Where the grasp frame should be while a controller moves with the object (pure numpy).

The object's state comes from the latest prediction (its RobotFrame's `motion`); the
grasp frame follows it at a height schedule (meet high, descend, hold at the grasp height, lift), and after the
grasp it carries the object's velocity on while braking to rest. Frames: the table frame, z up; yaw of the grasp
frame's x axis (rad), the fingers closing across it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SYMMETRY = math.pi / 2  # the cube looks the same every quarter turn: any of heading + k·π/2 grasps it


@dataclass(frozen=True)
class Target:
    """A desired grasp-frame state: position (m), velocity (m/s), yaw (rad) and yaw rate (rad/s)."""

    xyz: np.ndarray
    velocity: np.ndarray
    yaw: float
    yaw_rate: float


def grasp_yaw(quaternion) -> float:
    """The yaw (rad) of a grasp frame's x axis in the table plane, from its quaternion (x, y, z, w)."""
    x, y, z, w = (float(v) for v in quaternion)
    return math.atan2(2 * (x * y + w * z), 1 - 2 * (y * y + z * z))


def nearest_equivalent(yaw: float, reference: float, period: float = SYMMETRY) -> float:
    """yaw + k·period nearest to `reference` (rad)."""
    return reference + math.remainder(yaw - reference, period)


@dataclass
class HeightSchedule:
    """The grasp frame's height over time (m): `approach` until `t_descend`, then down to `grasp` and from `t_lift`
    up by `lift_height`, each with a trapezoidal speed profile (peak speed m/s, acceleration `accel` m/s²), so the
    vertical motion starts and stops smoothly. `held` is how long the descent has been held where it was (s).
    `back_off(t)` turns a descent back up to `approach` (from `z_rise` at `t_rise`) until the next `t_descend`."""

    grasp: float
    approach: float
    descend_speed: float
    lift_speed: float
    lift_height: float
    accel: float = 3.0
    t_descend: float = math.inf
    t_lift: float = math.inf
    held: float = 0.0
    t_rise: float = math.inf  # when a back-off began (s; inf: none)
    z_rise: float = math.nan

    def at(self, t: float) -> tuple[float, float]:
        """Height (m) and vertical speed (m/s) at trial time t."""
        if t >= self.t_lift:
            rise, speed = _trapezoid(t - self.t_lift, self.lift_height, self.lift_speed, self.accel)
            return self.grasp + rise, speed
        if self.t_rise <= t < self.t_descend:
            rise, speed = _trapezoid(t - self.t_rise, self.approach - self.z_rise, self.descend_speed, self.accel)
            return self.z_rise + rise, speed
        drop, speed = _trapezoid(
            t - self.t_descend - self.held, self.approach - self.grasp, self.descend_speed, self.accel
        )
        return self.approach - drop, -speed

    def back_off(self, t: float) -> None:
        """From trial time t rise back to the approach height (smoothly, from where the schedule is) and wait there
        for the next `t_descend`."""
        self.z_rise = self.at(t)[0]
        self.t_rise, self.t_descend, self.held = t, math.inf, 0.0

    def backed_off(self, t: float) -> bool:
        """Whether a back-off has reached the approach height by t (True when there was none)."""
        return math.isinf(self.t_rise) or t >= self.t_rise + _trapezoid_time(
            self.approach - self.z_rise, self.descend_speed, self.accel
        )

    def at_grasp_height(self) -> float:
        """When the descent reaches the grasp height (s)."""
        return self.t_descend + self.held + self.descent_s()

    def descent_s(self) -> float:
        """How long the descent from the approach height to the grasp height takes (s)."""
        return _trapezoid_time(self.approach - self.grasp, self.descend_speed, self.accel)

    def lift_done(self) -> float:
        return self.t_lift + _trapezoid_time(self.lift_height, self.lift_speed, self.accel)


def _trapezoid_time(distance: float, speed: float, accel: float) -> float:
    """Duration (s) of a rest-to-rest move of `distance` (m) at peak `speed` (m/s) and `accel` (m/s²)."""
    if speed * speed / accel >= distance:  # triangular
        return 2.0 * math.sqrt(distance / accel)
    return distance / speed + speed / accel


def _trapezoid(tau: float, distance: float, speed: float, accel: float) -> tuple[float, float]:
    """Distance covered (m) and speed (m/s) `tau` seconds into that move (0 before it, `distance` after)."""
    if tau <= 0:
        return 0.0, 0.0
    T = _trapezoid_time(distance, speed, accel)
    if tau >= T:
        return distance, 0.0
    peak = min(speed, math.sqrt(distance * accel))
    ta = peak / accel
    if tau < ta:
        return 0.5 * accel * tau**2, accel * tau
    if tau > T - ta:
        left = T - tau
        return distance - 0.5 * accel * left**2, accel * left
    return 0.5 * accel * ta**2 + peak * (tau - ta), peak


@dataclass(frozen=True)
class Carry:
    """After the grasp: the hand keeps the object's velocity at `t0` and brakes to rest at `brake` (m/s²)."""

    t0: float
    xy: np.ndarray
    velocity: np.ndarray
    yaw: float
    brake: float

    @property
    def stop(self) -> float:
        return self.t0 + float(np.hypot(*self.velocity)) / self.brake

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) (m) and velocity (m/s) at trial time t."""
        tau = min(max(0.0, t - self.t0), self.stop - self.t0)
        speed = float(np.hypot(*self.velocity))
        if speed < 1e-9:
            return self.xy.copy(), np.zeros(2)
        direction = self.velocity / speed
        xy = self.xy + direction * (speed * tau - 0.5 * self.brake * tau**2)
        return xy, direction * max(0.0, speed - self.brake * tau) if t < self.stop else np.zeros(2)
