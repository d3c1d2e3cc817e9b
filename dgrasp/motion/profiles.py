"""Speed profiles: how fast a carrier runs along its path after the first observation (pure numpy).

A profile gives the speed v(t) (m/s) and the distance travelled d(t) = ∫₀ᵗ v (m) for trial times t ≥ 0, exactly:
piecewise-linear speeds (steps, ramps, Akinola et al.'s segments, the random profile) by their knots, the
periodic and modulated ones in closed form. Every profile starts at its nominal speed v₀ at t = 0 (the carrier's
start-up ramp before t = 0 is dgrasp.motion.paths.SpeedProfile's), and none stops for good: that is refused by the spec.

`changes(until)` lists the instants (s) at which the speed jumps or starts or stops changing; `first_change` is the
first of them (NaN for a constant speed), the `t_change` column of trials.csv.

References
----------
Akinola, Xu, Varley, Watkins-Valls, Allen, "Dynamic Grasping with Reachability and Motion Awareness", IROS 2021:
the "vary speed" conveyor of 10 segments whose speed falls linearly from 1.0× to 0.6× of nominal.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from dgrasp import registry

MAX_CHANGES = 100_000  # a periodic profile lists at most this many changes
RANDOM_HORIZON = 600.0  # s: the random profile draws its changes this far (the longest trial sim.max_sim_s allows)


class Profile(ABC):
    """Speed v(t) and distance d(t) = ∫₀ᵗ v for t ≥ 0 (arrays in, arrays out; t < 0 is clipped to 0)."""

    speed0: float

    @abstractmethod
    def speed(self, t) -> np.ndarray:
        """Speed (m/s) at times t (s)."""

    @abstractmethod
    def distance(self, t) -> np.ndarray:
        """Distance travelled since t = 0 (m) at times t (s)."""

    @abstractmethod
    def changes(self, until: float) -> np.ndarray:
        """The instants (s) in [0, until] where the speed jumps, or starts or stops changing."""

    @property
    def first_change(self) -> float:
        """The first instant the speed departs from v₀ (s); NaN if it never does."""
        found = self.changes(RANDOM_HORIZON)
        return float(found[0]) if len(found) else math.nan


class Knots(Profile):
    """A piecewise-linear speed: on [T_k, T_k+1) v = a_k + b_k (t − T_k); constant a_K after the last knot.

    d(t) = D_k + a_k τ + b_k τ²/2 with τ = t − T_k and D_k the distance at T_k, exact. Knot times are
    non-decreasing; a jump is a segment of zero length.
    """

    def __init__(self, starts, speeds, slopes=None):
        self.T = np.asarray(starts, dtype=float)
        self.a = np.asarray(speeds, dtype=float)
        self.b = np.zeros_like(self.a) if slopes is None else np.asarray(slopes, dtype=float)
        if not (len(self.T) == len(self.a) == len(self.b) >= 1 and self.T[0] == 0.0):
            raise ValueError("knots: starts, speeds and slopes of equal length, the first start at t = 0")
        if np.any(np.diff(self.T) < 0) or self.b[-1] != 0.0:
            raise ValueError("knots: starts must be non-decreasing and the last segment constant")
        spans = np.diff(self.T)
        self.D = np.concatenate([[0.0], np.cumsum(self.a[:-1] * spans + 0.5 * self.b[:-1] * spans**2)])
        self.speed0 = float(self.a[0])

    def _segment(self, t):
        t = np.maximum(np.asarray(t, dtype=float), 0.0)
        i = np.searchsorted(self.T, t, side="right") - 1
        return t - self.T[i], i

    def speed(self, t) -> np.ndarray:
        tau, i = self._segment(t)
        return self.a[i] + self.b[i] * tau

    def distance(self, t) -> np.ndarray:
        tau, i = self._segment(t)
        return self.D[i] + self.a[i] * tau + 0.5 * self.b[i] * tau**2

    def changes(self, until: float) -> np.ndarray:
        ends = self.a[:-1] + self.b[:-1] * np.diff(self.T)  # speed at the end of each segment
        kink = (np.abs(ends - self.a[1:]) > 0) | (self.b[:-1] != self.b[1:])
        found = np.unique(self.T[1:][kink])
        return found[found <= until]


def constant(speed: float) -> Knots:
    return Knots([0.0], [speed])


def step(speed: float, at: float, to: float) -> Knots:
    """v₀ until `at` (s), then `to` (m/s)."""
    return Knots([0.0, at], [speed, to])


def ramp(speed: float, at: float, to: float, duration: float) -> Knots:
    """v₀ until `at`, then linearly to `to` over `duration` (s), then `to`."""
    if duration <= 0:
        return step(speed, at, to)
    return Knots([0.0, at, at + duration], [speed, speed, to], [0.0, (to - speed) / duration, 0.0])


def segments(speed: float, count: int, end_factor: float, length: float) -> Knots:
    """Akinola et al.'s "vary speed": `count` segments of equal length along the first `length` metres, their
    speeds falling linearly from v₀ to end_factor·v₀; the last speed holds after them."""
    factors = np.linspace(1.0, end_factor, count)
    durations = (length / count) / (speed * factors)
    return Knots(np.concatenate([[0.0], np.cumsum(durations[:-1])]), speed * factors)


def random_steps(speed: float, rate: float, low: float, high: float, rng: np.random.Generator | None) -> Knots:
    """Piecewise-constant: changes at a Poisson process of `rate` per second, each new speed uniform in [low, high]
    (m/s), drawn from `rng` in a fixed order (the gaps, then the speeds, in blocks), up to RANDOM_HORIZON. Without a
    generator (a nominal path, for checks before any trial) the speed stays v₀."""
    if rng is None:
        return constant(speed)
    block = math.ceil(rate * RANDOM_HORIZON + 6 * math.sqrt(rate * RANDOM_HORIZON) + 10)
    times: list[np.ndarray] = []
    speeds: list[np.ndarray] = []
    last = 0.0
    while last <= RANDOM_HORIZON:
        gaps = rng.exponential(1.0 / rate, block)
        values = rng.uniform(low, high, block)
        at = last + np.cumsum(gaps)
        keep = at <= RANDOM_HORIZON
        times.append(at[keep])
        speeds.append(values[keep])
        last = float(at[-1])
    return Knots(np.concatenate([[0.0], *times]), np.concatenate([[speed], *speeds]))


class StopAndGo(Profile):
    """Runs at v₀ for run_s, stops for stop_s, and again, for ever: d(t) = v₀ (n run_s + min(t − nP, run_s)) with
    P = run_s + stop_s and n = ⌊t / P⌋."""

    def __init__(self, speed: float, run_s: float, stop_s: float):
        self.speed0, self.run_s, self.stop_s = float(speed), float(run_s), float(stop_s)
        self.period = self.run_s + self.stop_s

    def speed(self, t) -> np.ndarray:
        t = np.maximum(np.asarray(t, dtype=float), 0.0)
        return np.where(np.mod(t, self.period) < self.run_s, self.speed0, 0.0)

    def distance(self, t) -> np.ndarray:
        t = np.maximum(np.asarray(t, dtype=float), 0.0)
        n = np.floor(t / self.period)
        return self.speed0 * (n * self.run_s + np.minimum(t - n * self.period, self.run_s))

    @property
    def first_change(self) -> float:
        return self.run_s

    def changes(self, until: float) -> np.ndarray:
        """As Profile.changes, at most MAX_CHANGES of them (the first)."""
        n = np.arange(0, min(int(until // self.period) + 2, MAX_CHANGES // 2 + 1))
        found = np.sort(np.concatenate([n * self.period + self.run_s, (n + 1) * self.period]))
        return found[found <= until]


class Modulated(Profile):
    """v(t) = v₀ (1 + A sin 2πt/T); d(t) = v₀ (t + A T/2π (1 − cos 2πt/T)). It changes from t = 0 on."""

    def __init__(self, speed: float, amplitude: float, period: float):
        self.speed0, self.amplitude, self.period = float(speed), float(amplitude), float(period)

    def speed(self, t) -> np.ndarray:
        t = np.maximum(np.asarray(t, dtype=float), 0.0)
        return self.speed0 * (1.0 + self.amplitude * np.sin(2 * np.pi * t / self.period))

    def distance(self, t) -> np.ndarray:
        t = np.maximum(np.asarray(t, dtype=float), 0.0)
        w = 2 * np.pi / self.period
        return self.speed0 * (t + self.amplitude / w * (1.0 - np.cos(w * t)))

    def changes(self, until: float) -> np.ndarray:
        return np.array([0.0]) if self.amplitude > 0 and until >= 0 else np.array([])


def drawn(value, rng: np.random.Generator | None) -> float:
    """A number, or a [low, high] range drawn uniformly from `rng` (its midpoint without a generator)."""
    if isinstance(value, list | tuple):
        lo, hi = (float(v) for v in value)
        return float(rng.uniform(lo, hi)) if rng is not None else 0.5 * (lo + hi)
    return float(value)


def constant_profile(spec, speed, rng) -> Knots:
    return constant(speed)


def step_profile(spec, speed, rng) -> Knots:
    return step(speed, drawn(spec.at, rng), spec.to)


def ramp_profile(spec, speed, rng) -> Knots:
    return ramp(speed, drawn(spec.at, rng), spec.to, spec.duration)


def stop_and_go_profile(spec, speed, rng) -> StopAndGo:
    return StopAndGo(speed, spec.run_s, spec.stop_s)


def segments_profile(spec, speed, rng) -> Knots:
    return segments(speed, spec.count, spec.end_factor, spec.length)


def random_profile(spec, speed, rng) -> Knots:
    return random_steps(speed, spec.rate, spec.low, spec.high, rng)


def modulated_profile(spec, speed, rng) -> Modulated:
    return Modulated(speed, spec.amplitude, spec.period)


def make_profile(spec_profile, speed: float, rng: np.random.Generator | None = None) -> Profile:
    """The profile a spec's `path.profile` names, at nominal speed `speed`; its random draws come from `rng`."""
    return registry.load("profile", spec_profile.type)(spec_profile, float(speed), rng)
