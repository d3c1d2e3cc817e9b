"""The `path` section: one model per path type, chosen by `type`, and the table area a path occupies."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from dgrasp.spec.types import NonNeg, Num, Pair, Pos, Section


class _PathBase(Section):
    speed: Pos = Field(0.1, description="Speed along the path (m/s).")
    ramp: NonNeg = Field(
        0.0, description="Time to ramp the carrier from rest to `speed` before observation starts (s)."
    )


class LinearPathSpec(_PathBase):
    type: Literal["linear"] = "linear"
    ramp: NonNeg = Field(
        0.25, description="Time to ramp the carrier from rest to `speed` before observation starts (s)."
    )
    x: Num = Field(0.6, description="Belt centre line, x in the table frame (m).")
    start_y: Num | None = Field(
        None, description="Where the object is at the first observation, y (m); null: start_distance upstream of y = 0."
    )
    start_distance: Annotated[Num, Field(ge=0, le=1)] = Field(
        0.4, description="With start_y null, the start is this far upstream of y = 0: y = −direction × distance (m)."
    )
    direction: Literal[1, -1] = Field(-1, description="Direction of motion along y: +1 or -1.")

    @property
    def y0(self) -> float:
        """The start y (m): start_y, or start_distance upstream of y = 0."""
        return self.start_y if self.start_y is not None else -self.direction * self.start_distance


class SinusoidalPathSpec(LinearPathSpec):
    type: Literal["sinusoidal"] = "sinusoidal"  # type: ignore[assignment]
    amplitude: Annotated[Num, Field(gt=0, le=0.3)] = Field(0.08, description="Lateral amplitude in x (m).")
    frequency: Annotated[Num, Field(gt=0, le=5)] = Field(0.25, description="Lateral oscillation (Hz).")
    ramp: NonNeg = Field(
        0.5, description="Time to ramp the carrier from rest to `speed` before observation starts (s)."
    )


class CircularPathSpec(_PathBase):
    type: Literal["circular"] = "circular"
    center: Pair = Field((0.6, 0.0), description="Circle centre (x, y) in the table frame (m).")
    radius: Annotated[Num, Field(gt=0.02, le=0.5)] = Field(0.15, description="Circle radius (m).")
    start_angle: Num = Field(90.0, description="Start angle, from +x towards +y (degrees).")
    direction: Literal[1, -1] = Field(1, description="+1 counter-clockwise seen from above, -1 clockwise.")
    ramp: NonNeg = Field(
        0.5, description="Time to ramp the carrier from rest to `speed` before observation starts (s)."
    )


PathSpec = Annotated[LinearPathSpec | SinusoidalPathSpec | CircularPathSpec, Field(discriminator="type")]

PATH_MODELS = {"linear": LinearPathSpec, "sinusoidal": SinusoidalPathSpec, "circular": CircularPathSpec}


def path_extent(path, size: float):
    """Yield (dotted key, axis, (min, max)) of the table area the path's object occupies (m)."""
    h = size / 2
    if path.type == "circular":
        cx, cy = path.center
        r = path.radius + h
        yield "path.center", "x", (cx - r, cx + r)
        yield "path.center", "y", (cy - r, cy + r)
        return
    amp = path.amplitude if path.type == "sinusoidal" else 0.0
    ramp_start = path.y0 - path.direction * path.speed * path.ramp / 2  # where the carrier starts from rest
    key = "path.start_y" if path.start_y is not None else "path.start_distance"
    yield "path.x", "x", (path.x - amp - h, path.x + amp + h)
    yield key, "y", (min(path.y0, ramp_start) - h, max(path.y0, ramp_start) + h)
