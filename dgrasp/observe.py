"""Observers: where the object appears to be, sampled at the observer's rate on the sim clock.

Every observer has the same interface: `due(t)` says whether a sample is due at sim time t (s), and
`observe(world)` returns an Observation (t, x, y in the table frame) or None when the object is not seen.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Observation:
    t: float
    x: float
    y: float


class GroundTruthObserver:
    """The object's true (x, y) from the simulator, plus Gaussian noise of `noise_std` metres per coordinate."""

    def __init__(self, rate_hz: float, noise_std: float, rng: np.random.Generator, start: float = 0.0):
        self.period = 1.0 / rate_hz
        self.noise_std = noise_std
        self.rng = rng
        self.next_t = start
        self.frames = 0
        self.misses = 0
        self.errors: list[float] = []

    def due(self, t: float) -> bool:
        return t >= self.next_t - 1e-9

    def observe(self, world) -> Observation | None:
        self.next_t += self.period
        self.frames += 1
        state = world.object_state()
        noise = self.rng.normal(0.0, self.noise_std, 2) if self.noise_std > 0 else np.zeros(2)
        x, y = state.position[:2] + noise
        self.errors.append(float(np.hypot(*noise)))
        return Observation(state.t, float(x), float(y))

    def stats(self) -> dict:
        return {
            "frames": self.frames,
            "frames_missed": self.misses,
            "obs_error_mean": float(np.mean(self.errors)) if self.errors else float("nan"),
        }


def make_observer(spec, rng: np.random.Generator, world=None):
    """The observer a spec asks for."""
    if spec.observer.type == "ground_truth":
        return GroundTruthObserver(spec.observer.rate_hz, spec.observer.noise_std, rng)
    raise ValueError(f"observer.type {spec.observer.type!r} is not available yet")
