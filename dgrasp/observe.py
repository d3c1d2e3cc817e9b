"""Observers: where the object appears to be, sampled at the observer's rate on the sim clock.

Every observer has the same interface: `due(t)` says whether a sample is due at sim time t (s); `observe(world)`
returns an Observation — (x, y) in the table frame at the sim time of the sample, and the sim time from which it
is available to the robot — or None when the object is not seen. Perception time is charged to the sim clock:
an observation becomes available `cost` seconds after its sample.
"""

from __future__ import annotations

import time

import numpy as np

from dgrasp.interface import Observation


class _Observer:
    def __init__(self, rate_hz: float):
        self.period = 1.0 / rate_hz
        self.next_t = 0.0
        self.frames = 0
        self.misses = 0
        self.occluded = 0
        self.out_of_view = 0
        self.errors: list[float] = []

    def due(self, t: float) -> bool:
        return t >= self.next_t - 1e-9

    def stats(self) -> dict:
        """Perception columns of trials.csv: frames taken, frames without the object and why (hidden by another
        body, or out of the image), mean position error (m)."""
        return {
            "frames": self.frames,
            "frames_missed": self.misses,
            "frames_occluded": self.occluded,
            "frames_out_of_view": self.out_of_view,
            "obs_error_mean": float(np.mean(self.errors)) if self.errors else float("nan"),
        }


class GroundTruthObserver(_Observer):
    """The object's true (x, y) from the simulator, plus Gaussian noise of `noise_std` metres per coordinate."""

    def __init__(self, world, spec, rng: np.random.Generator):
        super().__init__(spec.observer.rate_hz)
        self.noise_std, self.rng = spec.observer.noise_std, rng

    def observe(self, world) -> Observation | None:
        self.next_t += self.period
        self.frames += 1
        state = world.object_state()
        noise = self.rng.normal(0.0, self.noise_std, 2) if self.noise_std > 0 else np.zeros(2)
        x, y = state.position[:2] + noise
        self.errors.append(float(np.hypot(*noise)))
        return Observation(state.t, float(x), float(y), state.t)


class CameraObserver(_Observer):
    """The object's (x, y) from an RGB-D camera frame (segmentation + depth), or None when it is not seen.

    Each frame costs `frame_s` of sim time (compute_time model) or its measured render-and-locate wall time.
    """

    def __init__(self, world, spec, rng: np.random.Generator):
        from dgrasp.sim.camera import Camera, camera_pose

        super().__init__(spec.observer.rate_hz)
        self.world, self.spec = world, spec
        self.camera = Camera(world.client, camera_pose(spec.observer))
        self.measured = spec.planner.compute_time == "measured"
        self.noise_std, self.rng = spec.observer.noise_std, rng
        self.surfaces = (world.table, world.carrier.body)

    def observe(self, world) -> Observation | None:
        self.next_t += self.period
        self.frames += 1
        start = time.perf_counter()
        frame = self.camera.capture(rgb=False)
        sighting = self.camera.locate(frame, world.object, self.spec.object.size, self.surfaces)
        cost = time.perf_counter() - start if self.measured else self.spec.observer.frame_s
        if sighting.position is None:
            self.misses += 1
            self.occluded += sighting.reason == "occluded"
            self.out_of_view += sighting.reason != "occluded"
            return None
        x, y = sighting.position[:2]
        if self.noise_std > 0:
            x, y = np.array([x, y]) + self.rng.normal(0.0, self.noise_std, 2)
        truth = world.object_state().position
        self.errors.append(float(np.hypot(x - truth[0], y - truth[1])))
        return Observation(world.t, float(x), float(y), world.t + cost)


OBSERVERS = {"ground_truth": GroundTruthObserver, "camera": CameraObserver}


def make_observer(spec, rng: np.random.Generator, world):
    """The observer a spec asks for (a new observer type is one class here and one line in OBSERVERS)."""
    return OBSERVERS[spec.observer.type](world, spec, rng)
