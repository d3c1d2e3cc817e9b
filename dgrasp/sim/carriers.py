"""Carriers move the object by contact only, one class per path type, chosen through the registry (kind "carrier").

A linear belt is a static box held at its home pose whose base velocity is the belt's surface velocity; a circle
is a static turntable that really rotates; a sinusoid is a static carrier plate moved along the path with its
velocity set, so friction carries the object; a resting object (path.type static) lies on a fixed pad. Nothing
writes the object's pose or velocity.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np
import pybullet as pb
from pybullet_utils.bullet_client import BulletClient

from dgrasp import registry
from dgrasp.motion import paths
from dgrasp.spec.path_section import PLATE_MARGIN, TURNTABLE_MARGIN


class Carrier(ABC):
    """Moves the object by contact. `update(t)` sets the carrier for the step that starts at trial time t."""

    body: int

    @abstractmethod
    def update(self, t: float) -> None:
        """Pose and velocity of the carrier for the step starting at trial time t (s)."""

    def restart(self, path: paths.Path) -> None:
        """Carry `path` from its start, as a carrier built for it would (a reused world's next trial); the body's
        state has been restored to the one it was built with."""
        self.path = path


class LinearBelt(Carrier):
    """A static belt box back at its home pose every step with base velocity = surface velocity v(t)·axis.

    Along y (the default) the box spans the table's y extent at the belt's x; turned (path.angle, path.pose) it is
    twice the table's diagonal long, centred where its centre line passes nearest the table's centre, and turned
    to the belt's direction. A belt placed per trial (path.pose) is always the long box, so a reused world
    (restart) only moves it.

    The speed depends on t alone (not on the start offset), so it is remembered by t for as long as the speed
    profile stays the same: a reused world's trials share the same step times.
    """

    def __init__(self, client: BulletClient, path: paths.LinearPath, spec, dt: float):
        self.client, self.path = client, path
        (x0, x1), (y0, y1), h = spec.scene.table_x, spec.scene.table_y, spec.scene.belt_height
        self.along_y = float(path.axis[0]) == 0.0 and getattr(spec.path, "pose", None) is None
        self.centre, self.h = np.array([(x0 + x1) / 2, (y0 + y1) / 2]), h
        if self.along_y:
            half = [spec.scene.belt_width / 2, (y1 - y0) / 2, h / 2]
        else:
            half = [spec.scene.belt_width / 2, math.hypot(x1 - x0, y1 - y0), h / 2]
        self._place(path)
        self.body = box(client, half, self.home, mass=0.0, color=(0.15, 0.15, 0.15, 1))
        if not self.along_y:
            client.resetBasePositionAndOrientation(self.body, self.home, self.quat)
        client.changeDynamics(self.body, -1, lateralFriction=1.0)
        self._speeds: dict[float, float] = {}  # t (s) -> path speed (m/s)

    def _place(self, path: paths.LinearPath) -> None:
        """The box's home pose for `path`: at the belt's x along y, else centred nearest the table's centre."""
        ux, uy = (float(v) for v in path.axis)
        if self.along_y:
            self.home, self.quat = [float(path.origin[0]), float(self.centre[1]), self.h / 2], (0, 0, 0, 1)
        else:
            along = float((self.centre - path.origin) @ path.axis)
            cx, cy = path.origin + along * path.axis
            self.home = [float(cx), float(cy), self.h / 2]
            self.quat = self.client.getQuaternionFromEuler([0.0, 0.0, math.atan2(uy, ux) - math.pi / 2])
        self.axis = (ux, uy)

    def restart(self, path: paths.Path) -> None:
        """Carry `path`: the box at its home pose for it (a belt drawn per trial moves), the speeds remembered only
        while the profile is the same."""
        try:
            same = bool(path.profile == self.path.profile)
        except (TypeError, ValueError):  # a profile that does not compare as a whole
            same = False
        if not same:
            self._speeds = {}
        self.path = path
        self._place(path)
        if not self.along_y:
            self.client.resetBasePositionAndOrientation(self.body, self.home, self.quat)

    def update(self, t: float) -> None:
        speed = self._speeds.get(t)
        if speed is None:
            speed = self._speeds[t] = float(self.path.speed(t))
        self.client.resetBasePositionAndOrientation(self.body, self.home, self.quat)
        self.client.resetBaseVelocity(self.body, [self.axis[0] * speed, self.axis[1] * speed, 0.0], [0.0, 0.0, 0.0])


class CarrierPlate(Carrier):
    """A static plate moved along the path each step, turned to the path's heading, with its linear and angular
    velocity set to the path's: friction carries the object, whose faces stay aligned with its motion."""

    def __init__(self, client: BulletClient, path: paths.Path, spec, dt: float):
        self.client, self.path, self.dt = client, path, dt
        self.z = spec.scene.belt_height / 2
        half = spec.object.footprint / 2 + PLATE_MARGIN
        start_time = path.profile.start_time
        x, y = path.position(start_time)
        self.heading0 = float(path.heading(start_time))
        self.body = box(client, [half, half, self.z], [x, y, self.z], mass=0.0, color=(0.2, 0.3, 0.6, 1))
        client.changeDynamics(self.body, -1, lateralFriction=1.0)

    def restart(self, path: paths.Path) -> None:
        """The plate where a plate built for `path` would be: at its start, unturned (the heading is its zero)."""
        self.path = path
        start_time = path.profile.start_time
        x, y = path.position(start_time)
        self.heading0 = float(path.heading(start_time))
        self.client.resetBasePositionAndOrientation(self.body, [float(x), float(y), self.z], (0, 0, 0, 1))

    def update(self, t: float) -> None:
        x, y = self.path.position(t)
        vx, vy = self.path.velocity(t)
        h0, h1 = self.path.heading(t), self.path.heading(t + self.dt)
        turn = math.remainder(float(h1 - h0), 2 * math.pi) / self.dt
        quat = self.client.getQuaternionFromEuler([0.0, 0.0, float(h0) - self.heading0])
        self.client.resetBasePositionAndOrientation(self.body, [float(x), float(y), self.z], quat)
        self.client.resetBaseVelocity(self.body, [float(vx), float(vy), 0.0], [0.0, 0.0, turn])


class Turntable(Carrier):
    """A static disc about the circle's centre, turned each step to the path's angle with its angular velocity set."""

    def __init__(self, client: BulletClient, path: paths.CircularPath, spec, dt: float):
        self.client, self.path = client, path
        h = spec.scene.belt_height
        self.center = [float(path.center[0]), float(path.center[1]), h / 2]
        radius = path.radius + TURNTABLE_MARGIN
        shape = client.createCollisionShape(pb.GEOM_CYLINDER, radius=radius, height=h)
        visual = client.createVisualShape(pb.GEOM_CYLINDER, radius=radius, length=h, rgbaColor=(0.25, 0.25, 0.3, 1))
        self.body = client.createMultiBody(0.0, shape, visual, self.center)
        client.changeDynamics(self.body, -1, lateralFriction=1.0)

    def update(self, t: float) -> None:
        turned = self.path.direction * (float(self.path.arc(t)) - self.path.offset) / self.path.radius
        omega = self.path.direction * float(self.path.speed(t)) / self.path.radius
        quat = self.client.getQuaternionFromEuler([0.0, 0.0, turned])
        self.client.resetBasePositionAndOrientation(self.body, self.center, quat)
        self.client.resetBaseVelocity(self.body, [0.0, 0.0, 0.0], [0.0, 0.0, omega])


class Pad(Carrier):
    """A static pad under a resting object (path.type static): a square at the belt's height around path.position,
    PLATE_MARGIN beyond the object and the spread of its placement. It never moves."""

    def __init__(self, client: BulletClient, path: paths.StaticPath, spec, dt: float):
        self.client, self.path = client, path
        h = spec.scene.belt_height
        half = spec.object.footprint / 2 + PLATE_MARGIN + spec.path.spread
        x, y = spec.path.position
        self.body = box(client, [half, half, h / 2], [float(x), float(y), h / 2], mass=0.0, color=(0.3, 0.3, 0.35, 1))
        client.changeDynamics(self.body, -1, lateralFriction=1.0)

    def update(self, t: float) -> None:
        pass


def make_carrier(client: BulletClient, path: paths.Path, spec, dt: float) -> Carrier:
    """The carrier of the spec's path type, as the registry names it (kind "carrier")."""
    return registry.load("carrier", spec.path.type)(client, path, spec, dt)


def box(client: BulletClient, half, position, mass: float, color) -> int:
    """A box body (half-extents and position in m)."""
    shape = client.createCollisionShape(pb.GEOM_BOX, halfExtents=list(half))
    visual = client.createVisualShape(pb.GEOM_BOX, halfExtents=list(half), rgbaColor=list(color))
    return client.createMultiBody(mass, shape, visual, list(position))
