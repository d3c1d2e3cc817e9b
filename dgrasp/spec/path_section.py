"""The `path` section: one model per path type, chosen by `type`, and the table area a path occupies."""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from dgrasp.spec.profile_section import ConstantProfile, ProfileSpec
from dgrasp.spec.types import NonNeg, Num, Pair, Section

# Where each robot's base stands in the table frame (x, y) (m): the one list, read by dgrasp/sim/robots.py too.
ROBOT_BASE_XY = {"panda": (0.2, 0.0), "fetch": (0.17, 0.0)}

NumOrRange = Num | tuple[Num, Num]
MIN_SPEED = 1e-4  # m/s: the slowest carrier (0.1 mm/s)
MAX_RUNUP_S = 10.0  # s: the longest run-up before the first observation (a carrier's ramp, a base's start)
RunUp = Annotated[NonNeg, Field(le=MAX_RUNUP_S)]
PLATE_MARGIN = 0.05  # a carrier plate's or pad's half-size beyond the object's half-size (m)
TURNTABLE_MARGIN = 0.08  # turntable radius beyond the circle radius (m)


class PoseSpec(Section):
    """Akinola et al.'s belt placement: a number, or a [low, high] range drawn uniformly per trial."""

    distance: NumOrRange = Field(
        (0.3, 0.7), description="Distance of the belt's centre line from the robot base (m), > 0; [low, high]: drawn."
    )
    angle: NumOrRange = Field(
        (-90.0, 90.0),
        description="Polar angle of the centre line's point nearest the robot base, from +x towards +y (degrees); "
        "[low, high]: drawn. The belt runs across it, counter-clockwise around the base for direction +1.",
    )

    @model_validator(mode="after")
    def _valid(self) -> PoseSpec:
        for key in ("distance", "angle"):
            value = getattr(self, key)
            lo, hi = value if isinstance(value, tuple) else (value, value)
            if not lo <= hi:
                raise ValueError(f"path.pose.{key}: a range must be [low, high] with low <= high, got [{lo}, {hi}]")
        if min(self.distance if isinstance(self.distance, tuple) else (self.distance,)) <= 0:
            raise ValueError("path.pose.distance: must be > 0 (m)")
        return self


class _PathBase(Section):
    speed: Annotated[Num, Field(ge=MIN_SPEED)] = Field(0.1, description="Speed along the path (m/s).")
    ramp: RunUp = Field(0.0, description="Time to ramp the carrier from rest to `speed` before observation starts (s).")
    profile: ProfileSpec = Field(
        ConstantProfile(),
        description="How the speed changes after the first observation: `type` and its keys (path.profile.*).",
    )


class LinearPathSpec(_PathBase):
    type: Literal["linear"] = "linear"
    ramp: RunUp = Field(
        0.25, description="Time to ramp the carrier from rest to `speed` before observation starts (s)."
    )
    x: Num = Field(0.6, description="Belt centre line, x in the table frame (m).")
    start_y: Num | None = Field(
        None, description="Where the object is at the first observation, y (m); null: start_distance upstream of y = 0."
    )
    start_distance: Annotated[Num, Field(ge=0, le=1)] = Field(
        0.4, description="With start_y null, the start is this far upstream of y = 0: y = −direction × distance (m)."
    )
    direction: Literal[1, -1] = Field(
        -1, description="Direction of motion along y: +1 or -1 (with path.pose: +1 counter-clockwise around the base)."
    )
    angle: Num | None = Field(
        None,
        description="The belt's direction of motion in the table plane (degrees from +x towards +y), turned about "
        "(path.x, 0); the start is start_distance upstream of that point. null: along y by `direction` (±90°).",
    )
    pose: PoseSpec | None = Field(
        None, description="Place the belt per trial as Akinola et al. do (path.pose.*); null: by path.x and angle."
    )

    @property
    def y0(self) -> float:
        """The start y (m): start_y, or start_distance upstream of y = 0."""
        return self.start_y if self.start_y is not None else -self.direction * self.start_distance

    @property
    def turned(self) -> bool:
        """Whether the belt is placed by path.angle or path.pose rather than along y at path.x."""
        return self.angle is not None or self.pose is not None

    @model_validator(mode="after")
    def _placement(self) -> LinearPathSpec:
        given = self.model_fields_set
        if self.angle is not None and self.pose is not None:
            raise ValueError("path.angle: give path.angle or path.pose, not both")
        if self.angle is not None and "direction" in given:
            raise ValueError("path.direction: with path.angle the angle is the direction of motion; drop direction")
        if (self.angle is not None or self.pose is not None) and self.start_y is not None:
            raise ValueError("path.start_y: with path.angle or path.pose the start is path.start_distance upstream")
        return self


class SinusoidalPathSpec(LinearPathSpec):
    type: Literal["sinusoidal"] = "sinusoidal"  # type: ignore[assignment]
    amplitude: Annotated[Num, Field(gt=0, le=0.3)] = Field(0.08, description="Lateral amplitude in x (m).")
    frequency: Annotated[Num, Field(gt=0, le=5)] = Field(0.25, description="Lateral oscillation (Hz).")
    ramp: RunUp = Field(0.5, description="Time to ramp the carrier from rest to `speed` before observation starts (s).")


class CircularPathSpec(_PathBase):
    type: Literal["circular"] = "circular"
    center: Pair = Field((0.6, 0.0), description="Circle centre (x, y) in the table frame (m).")
    radius: Annotated[Num, Field(gt=0.02, le=0.5)] = Field(0.15, description="Circle radius (m).")
    start_angle: Num = Field(90.0, description="Start angle, from +x towards +y (degrees).")
    direction: Literal[1, -1] = Field(1, description="+1 counter-clockwise seen from above, -1 clockwise.")
    ramp: RunUp = Field(0.5, description="Time to ramp the carrier from rest to `speed` before observation starts (s).")


class StaticPathSpec(Section):
    """An object at rest on a fixed pad: the paper's static grasp test, and the resting object a moving base drives
    up to. It has no speed (0 m/s) and no profile."""

    type: Literal["static"] = "static"
    position: Pair = Field((0.6, 0.0), description="Where the object rests, (x, y) in the table frame (m).")
    spread: Annotated[Num, Field(ge=0, le=0.2)] = Field(
        0.0,
        description="Half-width of the square around `position` in which each trial places the object, drawn "
        "uniformly (m); 0: always at `position`.",
    )
    ramp: RunUp = Field(0.5, description="Time the object rests on its pad before observation starts (s).")

    @property
    def speed(self) -> float:
        return 0.0

    @property
    def profile(self) -> ConstantProfile:
        return ConstantProfile()


PathSpec = Annotated[
    LinearPathSpec | SinusoidalPathSpec | CircularPathSpec | StaticPathSpec, Field(discriminator="type")
]

PATH_MODELS = {
    "linear": LinearPathSpec,
    "sinusoidal": SinusoidalPathSpec,
    "circular": CircularPathSpec,
    "static": StaticPathSpec,
}


def path_extent(path, size: float, base=(0.0, 0.0)):
    """Yield (dotted key, axis, (min, max)) of the table area the path's object occupies at the start (m): the
    circle, or where a belt's object is from the carrier's start from rest to the first observation (every pose
    a path.pose range allows, sampled at its ends and 19 angles). `base` is the robot base (x, y)."""
    h = size / 2
    if path.type == "circular":
        cx, cy = path.center
        r = path.radius + h
        yield "path.center", "x", (cx - r, cx + r)
        yield "path.center", "y", (cy - r, cy + r)
        return
    if path.type == "static":
        (px, py), r = path.position, path.spread + h
        yield "path.position", "x", (px - r, px + r)
        yield "path.position", "y", (py - r, py + r)
        return
    amp = path.amplitude if path.type == "sinusoidal" else 0.0
    if path.angle is None and path.pose is None:
        ramp_start = path.y0 - path.direction * path.speed * path.ramp / 2  # where the carrier starts from rest
        key = "path.start_y" if path.start_y is not None else "path.start_distance"
        yield "path.x", "x", (path.x - amp - h, path.x + amp + h)
        yield key, "y", (min(path.y0, ramp_start) - h, max(path.y0, ramp_start) + h)
        return
    ramp = path.speed * path.ramp / 2
    points = [p for start, axis in _belt_starts(path, base) for p in (start, start - ramp * axis)]
    key = "path.pose" if path.pose is not None else "path.start_distance"
    for i, axis in enumerate(("x", "y")):
        values = [p[i] for p in points]
        yield key, axis, (min(values) - amp - h, max(values) + amp + h)


def _belt_starts(path, base):
    """(start, axis) pairs of a turned or posed belt, as dgrasp.motion.paths.belt_pose places it."""
    if path.pose is None:
        a = math.radians(path.angle)
        axis = np.array([math.cos(a), math.sin(a)])
        yield np.array([path.x, 0.0]) - path.start_distance * axis, axis
        return
    d, phi = ([v] if not isinstance(v, tuple) else [v[0], v[1]] for v in (path.pose.distance, path.pose.angle))
    angles = phi if len(phi) == 1 else [phi[0] + (phi[1] - phi[0]) * k / 18 for k in range(19)]
    for dist in d:
        for angle in angles:
            r = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
            axis = path.direction * np.array([-r[1], r[0]])
            yield np.asarray(base, dtype=float) + dist * r - path.start_distance * axis, axis
