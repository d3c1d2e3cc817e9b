"""The `base` section: a robot base that drives while the robot grasps, and the check that it keeps clear of the
carrier (the conveyor belt, turntable, carrier plate or pad on the table) and inside the scene.

Frames: the table frame (m, m/s); the base translates only. See dgrasp/odometry.py for the motion itself.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field, model_validator

from dgrasp.spec.path_section import MAX_RUNUP_S, PLATE_MARGIN, ROBOT_BASE_XY, TURNTABLE_MARGIN
from dgrasp.spec.types import Num, Pair, Pos, Section

# The base's footprint radius (m): the Fetch's round base (0.56 m across); for the Panda a 0.3 m platform.
BASE_RADIUS = {"panda": 0.15, "fetch": 0.28}
CHECK_DT = 0.02  # s: the base's path is checked at this spacing
MAX_BASE_SPEED = 2.0  # m/s: a mobile base's top speed (the Fetch's is 1 m/s)


class BaseSpec(Section):
    velocity: Pair = Field(
        (0.0, 0.0), description="The base's velocity (vx, vy) in the table frame from t = 0 (m/s); [0, 0]: fixed."
    )
    start: Pair = Field(
        (0.0, 0.0), description="The base's offset (dx, dy) from its home position at the first observation (m)."
    )
    stop_at: Num | None = Field(
        None, description="When the base has braked to rest (s after the first observation); null: it never stops."
    )
    acceleration: Pos = Field(
        0.5,
        description="Peak acceleration of the base's cosine speed ramps, from rest before t = 0 and braking (m/s²).",
    )
    wait: bool = Field(
        False,
        description="The arm starts planning only once the base is at rest (base.stop_at): drive, stop, then grasp. "
        "false: it plans and grasps while the base drives.",
    )

    @model_validator(mode="after")
    def _valid(self) -> BaseSpec:
        speed = math.hypot(*self.velocity)
        if speed > MAX_BASE_SPEED:
            raise ValueError(f"base.velocity: {speed:g} m/s; a base drives at most {MAX_BASE_SPEED:g} m/s")
        ramp = math.pi * speed / (2 * self.acceleration)
        if ramp > MAX_RUNUP_S:
            raise ValueError(
                f"base.acceleration: reaching {speed:g} m/s at {self.acceleration:g} m/s² takes {ramp:.3g} s; a run-up "
                f"is at most {MAX_RUNUP_S:g} s (raise base.acceleration)"
            )
        if self.stop_at is not None and self.stop_at < ramp:
            raise ValueError(
                f"base.stop_at: braking from {math.hypot(*self.velocity):g} m/s takes {ramp:.3f} s "
                f"(base.acceleration = {self.acceleration:g} m/s²); stop_at must be at least that"
            )
        if self.wait and (self.stop_at is None and any(self.velocity)):
            raise ValueError("base.wait: a base that waits must stop: give base.stop_at")
        return self


def carrier_distance(spec, points: np.ndarray) -> np.ndarray:
    """Distance (m) from table-frame points (N, 2) to the footprint of the path's carrier (<= 0 inside)."""
    path, obj = spec.path, spec.object.footprint
    p = np.asarray(points, dtype=float)
    if path.type == "circular":
        return np.linalg.norm(p - np.asarray(path.center), axis=1) - (path.radius + TURNTABLE_MARGIN)
    if path.type == "static":
        q = np.abs(p - np.asarray(path.position)) - (obj / 2 + PLATE_MARGIN + path.spread)
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        return np.where((q > 0).any(axis=1), outside, q.max(axis=1))
    angle = math.radians(path.angle) if path.angle is not None else math.pi / 2
    normal = np.array([-math.sin(angle), math.cos(angle)])
    half = spec.scene.belt_width / 2
    if path.type == "sinusoidal":
        half = path.amplitude + max(half, obj / 2 + PLATE_MARGIN)
    return np.abs((p - np.array([path.x, 0.0])) @ normal) - half


def base_problem(spec) -> str | None:
    """Why the spec's base motion cannot be driven (the key first, as in 'base.velocity: ...'); None if it can."""
    from dgrasp.motion.odometry import base_motion

    b = spec.base
    if b.velocity == (0.0, 0.0) and b.start == (0.0, 0.0):
        return None
    if getattr(spec.path, "pose", None) is not None:
        return "base.velocity: a belt placed per trial (path.pose) is not supported with a moving or offset base"
    motion = base_motion(spec)
    end = min(motion.at_rest_from(), spec.sim.max_sim_s) if motion.moves else 0.0
    times = np.arange(min(motion.start_time, 0.0), end + CHECK_DT, CHECK_DT)
    centres = np.asarray(ROBOT_BASE_XY[spec.robot]) + motion.offset(times)
    radius = BASE_RADIUS[spec.robot]
    clear = carrier_distance(spec, centres) - radius
    (x0, x1), (y0, y1) = spec.scene.table_x, spec.scene.table_y
    inside = (centres[:, 0] >= x0) & (centres[:, 0] <= x1) & (centres[:, 1] >= y0) & (centres[:, 1] <= y1)
    bad = np.flatnonzero((clear <= 0) | ~inside)
    if not len(bad):
        return None
    i = int(bad[0])
    key = "base.start" if times[i] <= 0 else "base.velocity"
    where = (
        f"at t = {times[i]:.2f} s (offset [{centres[i, 0] - ROBOT_BASE_XY[spec.robot][0]:+.3f}, "
        f"{centres[i, 1] - ROBOT_BASE_XY[spec.robot][1]:+.3f}] m)"
    )
    if not inside[i]:
        return (
            f"{key}: the base would leave the scene (scene.table_x, scene.table_y) {where}; stop it with base.stop_at"
        )
    return (
        f"{key}: the base's footprint (radius {radius} m) would run into the {spec.path.type} path's carrier {where}; "
        "start it farther away or stop it earlier (base.stop_at)"
    )
