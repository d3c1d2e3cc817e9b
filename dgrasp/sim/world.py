"""The physical world of a trial: one DIRECT physics client with the table, a carrier, the object and the arm.

The object moves only by contact. A linear belt is a static box held at its home pose whose base velocity is the
belt's surface velocity; a circle is a static turntable that really rotates; a sinusoid is a static carrier plate
moved along the path with its velocity set, so friction carries the object. Nothing writes the object's pose or
velocity after it is placed at rest.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
import pybullet as pb
from pybullet_utils.bullet_client import BulletClient

from dgrasp import paths
from dgrasp.sim.arm import Arm, new_client
from dgrasp.sim.robots import robot_model
from dgrasp.spec import ExperimentSpec

TABLE_THICKNESS = 0.05
PLATE_MARGIN = 0.05  # carrier plate half-size beyond the object's half-size (m)
TURNTABLE_MARGIN = 0.08  # turntable radius beyond the circle radius (m)


class WorldError(RuntimeError):
    """The simulation left the physically meaningful state: non-finite numbers or an object off the table."""

    def __init__(self, reason: str, detail: str):
        self.reason, self.detail = reason, detail
        super().__init__(f"{reason}: {detail}")


@dataclass(frozen=True)
class ObjectState:
    """The object's pose and velocity in the table frame: position (m), yaw (rad), linear velocity (m/s)."""

    t: float
    position: np.ndarray
    yaw: float
    velocity: np.ndarray
    quaternion: np.ndarray


class Carrier(ABC):
    """Moves the object by contact. `update(t)` sets the carrier for the step that starts at trial time t."""

    body: int

    @abstractmethod
    def update(self, t: float) -> None:
        """Pose and velocity of the carrier for the step starting at trial time t (s)."""


class LinearBelt(Carrier):
    """A static belt box back at its home pose every step with base velocity = surface velocity (0, ±v, 0)."""

    def __init__(self, client: BulletClient, path: paths.LinearPath, spec: ExperimentSpec):
        self.client, self.path = client, path
        (y0, y1), h = spec.scene.table_y, spec.scene.belt_height
        self.home = [path.x, (y0 + y1) / 2, h / 2]
        half = [spec.scene.belt_width / 2, (y1 - y0) / 2, h / 2]
        self.body = _box(client, half, self.home, mass=0.0, color=(0.15, 0.15, 0.15, 1))
        client.changeDynamics(self.body, -1, lateralFriction=1.0)

    def update(self, t: float) -> None:
        vy = self.path.direction * float(self.path.speed(t))
        self.client.resetBasePositionAndOrientation(self.body, self.home, (0, 0, 0, 1))
        self.client.resetBaseVelocity(self.body, [0.0, vy, 0.0], [0.0, 0.0, 0.0])


class CarrierPlate(Carrier):
    """A static plate moved along the path each step, turned to the path's heading, with its linear and angular
    velocity set to the path's: friction carries the object, whose faces stay aligned with its motion."""

    def __init__(self, client: BulletClient, path: paths.Path, spec: ExperimentSpec, start_time: float, dt: float):
        self.client, self.path, self.dt = client, path, dt
        self.z = spec.scene.belt_height / 2
        half = spec.object.size / 2 + PLATE_MARGIN
        x, y = path.position(start_time)
        self.heading0 = float(path.heading(start_time))
        self.body = _box(client, [half, half, self.z], [x, y, self.z], mass=0.0, color=(0.2, 0.3, 0.6, 1))
        client.changeDynamics(self.body, -1, lateralFriction=1.0)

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

    def __init__(self, client: BulletClient, path: paths.CircularPath, spec: ExperimentSpec):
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


def _box(client: BulletClient, half, position, mass: float, color) -> int:
    shape = client.createCollisionShape(pb.GEOM_BOX, halfExtents=list(half))
    visual = client.createVisualShape(pb.GEOM_BOX, halfExtents=list(half), rgbaColor=list(color))
    return client.createMultiBody(mass, shape, visual, list(position))


class World:
    """Owns one BulletClient (DIRECT) and everything in it. Time `t` is trial time (s): t = 0 at first observation.

    Use as a context manager, or call close() in a `finally`.
    """

    def __init__(
        self, spec: ExperimentSpec, start_offset: float = 0.0, with_object: bool = True, visual: bool | None = None
    ):
        """`visual`: load the robot's visual meshes (for cameras; default: when the observer is a camera)."""
        self.spec = spec
        self.with_object = with_object
        self.visual = spec.observer.type == "camera" if visual is None else visual
        self.dt = 1.0 / spec.sim.rate_hz
        self.client = new_client()
        try:
            self._build(start_offset)
        except BaseException:
            self.close()
            raise

    def _build(self, start_offset: float) -> None:
        c, spec = self.client, self.spec
        c.setTimeStep(self.dt)
        c.setGravity(0, 0, -9.81)
        c.setPhysicsEngineParameter(deterministicOverlappingPairs=1)
        (x0, x1), (y0, y1) = spec.scene.table_x, spec.scene.table_y
        self.table = _box(
            c,
            [(x1 - x0) / 2, (y1 - y0) / 2, TABLE_THICKNESS / 2],
            [(x0 + x1) / 2, (y0 + y1) / 2, -TABLE_THICKNESS / 2],
            mass=0.0,
            color=(0.75, 0.6, 0.45, 1),
        )
        self.path = paths.from_spec(spec.path, offset=start_offset)
        self.t = self.path.profile.start_time
        if spec.path.type == "linear":
            self.carrier: Carrier = LinearBelt(c, self.path, spec)
        elif spec.path.type == "circular":
            self.carrier = Turntable(c, self.path, spec)
        else:
            self.carrier = CarrierPlate(c, self.path, spec, self.t, self.dt)
        self.surface_z = spec.scene.belt_height
        self.object = self._place_object() if self.with_object else None
        self.model = robot_model(spec.robot, spec.arm.torso_height)
        self.arm = Arm(c, self.model, spec.arm.velocity_scale, spec.arm.acceleration_scale, visual=self.visual)
        c.setCollisionFilterPair(self.arm.body, self.table, -1, -1, 0)

    def _place_object(self) -> int:
        c, size = self.client, self.spec.object.size
        x, y = self.path.position(self.t)
        # A cube looks the same every quarter turn; the remainder also avoids an exact ±90° yaw, at which Bullet's
        # box-box contact on the belt makes the cube creep 0.3 % fast and sink 0.6 mm.
        yaw = math.remainder(float(self.path.heading(self.t)), math.pi / 2)
        shape = c.createCollisionShape(pb.GEOM_BOX, halfExtents=[size / 2] * 3)
        visual = c.createVisualShape(pb.GEOM_BOX, halfExtents=[size / 2] * 3, rgbaColor=[0.85, 0.15, 0.1, 1])
        z = self.surface_z + size / 2
        quat = c.getQuaternionFromEuler([0, 0, yaw])
        body = c.createMultiBody(self.spec.object.mass, shape, visual, [float(x), float(y), z], quat)
        c.changeDynamics(
            body, -1, lateralFriction=self.spec.object.friction, spinningFriction=0.001, rollingFriction=0.0
        )
        return body

    # -- stepping -------------------------------------------------------------------------------------------

    def step(self, n: int = 1) -> None:
        """Advance n physics steps: carrier and arm targets for each step, then the step itself."""
        for _ in range(n):
            self.carrier.update(self.t)
            self.arm.command(self.t + self.dt)
            self.client.stepSimulation()
            self.t += self.dt
        self.check()

    def run_until(self, t_end: float) -> None:
        """Step until sim time reaches t_end (s)."""
        n = int(np.ceil((t_end - self.t) / self.dt - 1e-9))
        if n > 0:
            self.step(n)

    def check(self) -> None:
        """Raise WorldError when the object's state is non-finite or it has left the table."""
        if self.object is None:
            return
        pos, quat = self.client.getBasePositionAndOrientation(self.object)
        if not np.all(np.isfinite(pos)) or not np.all(np.isfinite(quat)):
            raise WorldError("diverged", f"non-finite object state at t = {self.t:.3f} s")
        (x0, x1), (y0, y1) = self.spec.scene.table_x, self.spec.scene.table_y
        if pos[2] < -0.2 or not (x0 - 0.2 <= pos[0] <= x1 + 0.2 and y0 - 0.2 <= pos[1] <= y1 + 0.2):
            raise WorldError("out_of_workspace", f"object at {np.round(pos, 3).tolist()} at t = {self.t:.3f} s")

    # -- state ---------------------------------------------------------------------------------------------

    def object_state(self) -> ObjectState:
        pos, quat = self.client.getBasePositionAndOrientation(self.object)
        vel, _ = self.client.getBaseVelocity(self.object)
        yaw = self.client.getEulerFromQuaternion(quat)[2]
        return ObjectState(self.t, np.array(pos), float(yaw), np.array(vel), np.array(quat))

    def contacts(self, a: int, b: int, link_a: int | None = None) -> list:
        if link_a is None:
            return self.client.getContactPoints(a, b)
        return self.client.getContactPoints(a, b, link_a)

    def arm_touches(self, body: int) -> str:
        """The name of an arm link touching `body` now, or "" when none does."""
        contacts = self.client.getContactPoints(self.arm.body, body)
        if not contacts:
            return ""
        link = contacts[0][3]
        return self.arm.link_name(link)

    def save(self) -> int:
        return self.client.saveState()

    def restore(self, state: int, t: float) -> None:
        self.client.restoreState(state)
        self.t = t

    def close(self) -> None:
        if getattr(self, "client", None) is not None:
            self.client.disconnect()
            self.client = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
