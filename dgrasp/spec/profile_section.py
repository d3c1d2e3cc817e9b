"""The `path.profile` section: how the carrier's speed changes after the first observation, one model per type.

Every profile starts at `path.speed` (m/s) at t = 0 and must never stop the object for good; speeds are m/s,
times seconds from the first observation. A time written [low, high] is drawn uniformly per trial from the
trial's generator (dgrasp.motion.paths.from_spec says in which order).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from dgrasp.spec.types import Int, NonNeg, Num, Pos, Section

TimeOrRange = NonNeg | tuple[NonNeg, NonNeg]


def _check_range(key: str, value) -> None:
    if isinstance(value, tuple) and not value[0] <= value[1]:
        raise ValueError(f"{key}: a range must be [low, high] with low <= high, got [{value[0]}, {value[1]}]")


def _latest(value) -> float:
    return value[1] if isinstance(value, tuple) else value


class ConstantProfile(Section):
    type: Literal["constant"] = "constant"

    def first_change_bound(self, speed: float) -> float | None:
        """The latest time (s) the first change can come, for the check against sim.max_sim_s; None: no change."""
        return None


class StepProfile(Section):
    type: Literal["step"] = "step"
    at: TimeOrRange = Field(
        1.0, description="When the speed changes (s after the first observation); [low, high]: drawn uniformly."
    )
    to: Num = Field(0.2, description="The speed after the change (m/s), > 0.")

    @model_validator(mode="after")
    def _valid(self) -> StepProfile:
        _check_range("path.profile.at", self.at)
        _positive_speed("path.profile.to", self.to)
        return self

    def first_change_bound(self, speed: float) -> float | None:
        return _latest(self.at)


class RampProfile(StepProfile):
    type: Literal["ramp"] = "ramp"  # type: ignore[assignment]
    duration: Annotated[NonNeg, Field(le=600)] = Field(
        1.0, description="Time over which the speed moves linearly to `to` (s)."
    )


class StopAndGoProfile(Section):
    type: Literal["stop_and_go"] = "stop_and_go"
    run_s: Pos = Field(1.0, description="Running time between stops (s).")
    stop_s: Pos = Field(0.5, description="Length of each stop (s); the carrier then runs again at `path.speed`.")

    def first_change_bound(self, speed: float) -> float | None:
        return self.run_s


class SegmentsProfile(Section):
    type: Literal["segments"] = "segments"
    count: Annotated[Int, Field(ge=2, le=1000)] = Field(10, description="Segments of equal length along the path.")
    end_factor: Num = Field(
        0.6, description="Speed of the last segment as a factor of `path.speed` (> 0); the factors fall linearly."
    )
    length: Annotated[Num, Field(gt=0, le=10)] = Field(
        1.0, description="Path length the segments divide (m); the last segment's speed holds beyond it."
    )

    @model_validator(mode="after")
    def _valid(self) -> SegmentsProfile:
        _positive_speed("path.profile.end_factor", self.end_factor, "a factor")
        return self

    def first_change_bound(self, speed: float) -> float | None:
        return self.length / self.count / speed


class RandomProfile(Section):
    type: Literal["random"] = "random"
    rate: Annotated[Num, Field(gt=0, le=10)] = Field(
        1.0, description="Speed changes per second (a Poisson process; the times are drawn per trial)."
    )
    low: Num = Field(0.05, description="Lowest speed after a change (m/s), > 0; speeds are drawn uniformly.")
    high: Num = Field(0.3, description="Highest speed after a change (m/s), >= low.")

    @model_validator(mode="after")
    def _valid(self) -> RandomProfile:
        _positive_speed("path.profile.low", self.low)
        _positive_speed("path.profile.high", self.high)
        if self.low > self.high:
            raise ValueError(f"path.profile.low: must not exceed path.profile.high = {self.high}, got {self.low}")
        return self

    def first_change_bound(self, speed: float) -> float | None:
        return 1.0 / self.rate  # the mean wait for the first change


class ModulatedProfile(Section):
    type: Literal["modulated"] = "modulated"
    amplitude: Num = Field(
        0.3, description="Relative amplitude A of speed × (1 + A·sin 2πt/period), 0 ≤ A ≤ 1 (above 1 it reverses)."
    )
    period: Annotated[Num, Field(gt=0, le=600)] = Field(2.0, description="Period of the modulation (s).")

    @model_validator(mode="after")
    def _valid(self) -> ModulatedProfile:
        if not 0 <= self.amplitude <= 1:
            raise ValueError(
                f"path.profile.amplitude: must be in [0, 1] (above 1 the speed turns negative), got {self.amplitude}"
            )
        return self

    def first_change_bound(self, speed: float) -> float | None:
        return 0.0


SHORTEST = {"stop_and_go": (("run_s", 1), ("stop_s", 1)), "modulated": (("period", 2),)}  # in physics steps


def unresolved_profile(profile, rate_hz: float) -> str | None:
    """Why a profile's times are too short for the physics to resolve ('path.profile.KEY: ...'): a stop_and_go run
    or stop shorter than one physics step (1/rate_hz s), a modulation period shorter than two; None if none is."""
    step = 1.0 / rate_hz
    for key, steps in SHORTEST.get(profile.type, ()):
        value = getattr(profile, key)
        if value < steps * step:
            what = "two physics steps" if steps == 2 else "a physics step"
            return (
                f"path.profile.{key}: {value:g} s is shorter than {what} ({steps * step:g} s at sim.rate_hz = "
                f"{rate_hz:g} Hz)"
            )
    return None


def _positive_speed(key: str, value: float, what: str = "a speed") -> None:
    if value < 0:
        raise ValueError(f"{key}: {what} must be > 0, got {value} (negative speeds are not allowed)")
    if value == 0:
        raise ValueError(f"{key}: {what} of 0 would stop the object for good; use stop_and_go for stops")


ProfileSpec = Annotated[
    ConstantProfile | StepProfile | RampProfile | StopAndGoProfile | SegmentsProfile | RandomProfile | ModulatedProfile,
    Field(discriminator="type"),
]

PROFILE_MODELS = {
    "constant": ConstantProfile,
    "step": StepProfile,
    "ramp": RampProfile,
    "stop_and_go": StopAndGoProfile,
    "segments": SegmentsProfile,
    "random": RandomProfile,
    "modulated": ModulatedProfile,
}
