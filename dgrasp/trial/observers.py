"""Observers: where the object appears to be, sampled at the observer's rate on the sim clock.

Every observer has the same interface: `due(t)` says whether a sample is due at sim time t (s); `observe(world)`
returns an Observation — (x, y) in the table frame at the sim time of the sample, and the sim time from which it
is available to the robot — or None when the object is not seen. Perception time is charged to the sim clock:
an observation becomes available `cost` seconds after its sample.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from dgrasp import registry
from dgrasp.controllers.interface import Observation


@dataclasses.dataclass(frozen=True)
class ObserverStats:
    """The observer's columns of trials.csv: frames taken, frames without the object and why (hidden by another
    body, or out of the image), and the mean position error of what it saw (m)."""

    frames: int = 0
    frames_missed: int = 0
    frames_occluded: int = 0
    frames_out_of_view: int = 0
    obs_error_mean: float = float("nan")


class _Observer:
    yaw_period = math.pi  # the yaw an observer reports, at worst modulo a half turn (rad)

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

    def stats(self) -> ObserverStats:
        """What the observer saw in the trial (its trials.csv columns)."""
        return ObserverStats(
            frames=self.frames,
            frames_missed=self.misses,
            frames_occluded=self.occluded,
            frames_out_of_view=self.out_of_view,
            obs_error_mean=float(np.mean(self.errors)) if self.errors else float("nan"),
        )


class GroundTruthObserver(_Observer):
    """The object's true (x, y) from the simulator, plus Gaussian noise of `noise_std` metres per coordinate."""

    yaw_period = 2 * math.pi  # the object frame's yaw, a whole turn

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
        return Observation(state.t, float(x), float(y), state.t, float(state.yaw), self.yaw_period)


ACQUIRE_SCALE = 4  # the full view that (re)acquires the object is rendered at 1/ACQUIRE_SCALE of each side
WINDOW_MARGIN = 0.02  # m beyond the object's bounding sphere around its predicted position
TRUST_S = 0.1  # s: a window without the object means "not visible" this long after the object was last located
LOST_S = 0.5  # s: after this long without locating the object, frames start from the full view


class CameraObserver(_Observer):
    """The object's (x, y) from an RGB-D camera frame (segmentation + depth), or None when it is not seen.

    Frames render the world's perception copy (dgrasp/sim/perception.py). Once the object has been located, a frame
    renders only a window about where it should be now (from its last two positions), at the image's own pixel
    density; the full view (at 1/ACQUIRE_SCALE, then a window at full density where it showed the object) only
    acquires it, or reacquires it when the window cuts it or it has not been located for LOST_S (TRUST_S for a
    window that does not show it at all). Each frame costs `frame_s` of sim time (compute_time model) or its
    measured render-and-locate wall time.
    """

    yaw_period = math.pi  # from the top face's long axis: which end is which is not seen

    def __init__(self, world, spec, rng: np.random.Generator):
        from dgrasp.sim.camera import Camera, camera_pose

        super().__init__(spec.observer.rate_hz)
        self.world, self.spec = world, spec
        pose = camera_pose(spec.observer)
        client = world.perception().client
        self.camera = Camera(client, pose)
        small = dataclasses.replace(pose, width=pose.width // ACQUIRE_SCALE, height=pose.height // ACQUIRE_SCALE)
        self.coarse = Camera(client, small)
        self.measured = spec.planner.compute_time == "measured"
        self.noise_std, self.rng = spec.observer.noise_std, rng
        self.surfaces = (world.table, world.carrier.body)
        self.radius = 0.87 * spec.object.footprint + WINDOW_MARGIN  # a cube's half-diagonal and the margin (m)
        self.located: list[tuple[float, np.ndarray]] = []  # (t, centre) of the last two frames that located it
        self.seen: tuple[float, np.ndarray] | None = None  # (t, centre or rough position) of the last that showed it
        self.renders = {"window": 0, "coarse": 0, "full": 0}
        self.pixels = 0
        self.views = self._views(world)

    def observe(self, world) -> Observation | None:
        self.next_t += self.period
        self.frames += 1
        start = time.perf_counter()
        sighting = self._look(world)
        cost = time.perf_counter() - start if self.measured else self.spec.observer.frame_s
        if sighting.position is None:
            self.misses += 1
            self.occluded += sighting.reason == "occluded"
            self.out_of_view += sighting.reason != "occluded"
            return None
        if self.views is None:
            centre, yaw = sighting.position, self._yaw(world, sighting)
        else:
            centre, yaw = self.views.pose(sighting)
        x, y = centre[:2]
        if self.noise_std > 0:
            x, y = np.array([x, y]) + self.rng.normal(0.0, self.noise_std, 2)
        truth = world.object_state().position
        self.errors.append(float(np.hypot(x - truth[0], y - truth[1])))
        return Observation(world.t, float(x), float(y), world.t + cost, yaw, self.yaw_period)

    def _views(self, world):
        """The object's rendered views (dgrasp/sim/views.py), by which a sighting's top-face centre becomes the body's
        origin; None for the cube (its top is above its centre) and a camera that sees none of its views. Seeing
        does not depend on grasping: an object no grasp holds has its views too."""
        from dgrasp.sim.objects import model_of
        from dgrasp.sim.views import object_views

        if model_of(world.spec.object.shape).symmetric:
            return None
        return object_views(world, self.camera, self.surfaces)

    @staticmethod
    def _yaw(world, sighting) -> float:
        """The yaw (rad, mod π) of an object without views (a box): its top face's long axis against the object
        model's footprint axis; NaN when either has none."""
        model_axis = getattr(world.grasp, "axis", float("nan"))
        return float(math.remainder(sighting.axis - model_axis, math.pi))

    def _look(self, world):
        """Locate the object in a window about its predicted position, else by (re)acquiring it."""
        scene, t = world.perception(), world.t
        window = self._window(t)
        if window is not None:
            sighting = self._render(scene, self.camera, window, world)
            fresh = t - self.seen[0] <= TRUST_S + 1e-9
            if sighting.reason != "cut by the window" and (sighting.reason != "out of view" or fresh):
                return self._keep(t, sighting)
        coarse = self._render(scene, self.coarse, None, world, min_pixels=1)
        if coarse.rough is None:
            return coarse
        window = self.camera.window_around(coarse.rough, self.radius + 2 * WINDOW_MARGIN)
        if window is not None:
            sighting = self._render(scene, self.camera, window, world)
            if sighting.reason != "cut by the window":
                return self._keep(t, sighting)
        return self._keep(t, self._render(scene, self.camera, None, world))

    def _window(self, t: float):
        """The window about the object's position at t (s): where it was last seen, moved on at the velocity between
        the last two frames that located it; None when it has not been seen for LOST_S."""
        if self.seen is None or t - self.seen[0] > LOST_S:
            return None
        (t0, p0), (t1, p1) = self.located[0], self.located[-1]
        v = (p1 - p0) / (t1 - t0) if t1 > t0 else np.zeros(3)
        stale = t - self.seen[0]
        radius = self.radius + 0.5 * float(np.linalg.norm(v)) * stale  # half what it may stray off the line
        return self.camera.window_around(self.seen[1] + v * stale, radius)

    def _render(self, scene, camera, window, world, min_pixels: int | None = None):
        scene.cull(camera, window)
        frame = camera.capture(rgb=False, window=window)
        self.renders["window" if window is not None else "coarse" if camera is self.coarse else "full"] += 1
        self.pixels += frame.depth.size
        signature = self.views is not None  # matched against the object's views
        return camera.locate(frame, world.object, self.spec.object.size, self.surfaces, min_pixels, signature)

    def _keep(self, t: float, sighting):
        """Remember where a frame showed the object (its centre, else its visible part) before returning it."""
        if sighting.position is not None:
            self.located = [*self.located[-1:], (t, sighting.position.copy())]
            self.seen = self.located[-1]
        elif sighting.rough is not None and self.located:
            self.seen = (t, sighting.rough)
        return sighting

    def render_stats(self) -> dict:
        """What perception rendered: frames by kind (window, coarse full view, full view) and pixels in all."""
        return {**self.renders, "pixels": self.pixels}


def make_observer(spec, rng: np.random.Generator, world):
    """The observer a spec asks for, as the registry names it (kind "observer")."""
    return registry.load("observer", spec.observer.type)(world, spec, rng)
