"""The physical world of a trial: one DIRECT physics client with the table, a carrier, the object and the arm.

The object moves only by contact with its carrier (dgrasp/sim/carriers.py). Nothing writes the object's pose or
velocity after it is placed at rest.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from dgrasp.motion import paths
from dgrasp.motion.odometry import base_motion
from dgrasp.planning.grasp import Grasp, quaternion_matrix, start_yaw
from dgrasp.sim.arm import Arm, new_client
from dgrasp.sim.carriers import box, make_carrier
from dgrasp.sim.objects import built_orientation, model_of, object_grasp, rest_pose
from dgrasp.sim.platform import Platform
from dgrasp.sim.robots import robot_model
from dgrasp.spec import ExperimentSpec
from dgrasp.spec.path_section import ROBOT_BASE_XY

TABLE_THICKNESS = 0.05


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


class World:
    """Owns one BulletClient (DIRECT) and everything in it. Time `t` is trial time (s): t = 0 at first observation.

    Use as a context manager, or call close() in a `finally`.
    """

    def __init__(
        self,
        spec: ExperimentSpec,
        start_offset: float = 0.0,
        with_object: bool = True,
        visual: bool | None = None,
        path_rng: np.random.Generator | None = None,
    ):
        """`visual`: load the robot's visual meshes, for pictures (default: no; the perception camera renders a copy
        of the world drawn from cheaper geometry, `perception()`). `path_rng` draws what the path leaves to chance
        (a belt pose, a profile's changes; dgrasp.motion.paths.from_spec); without it ranges take their midpoints."""
        self.spec = spec
        self.path_rng = path_rng
        self.with_object = with_object
        self.visual = bool(visual)
        self.dt = 1.0 / spec.sim.rate_hz
        self._perception = None
        self.physics_s = 0.0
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
        self.table = box(
            c,
            [(x1 - x0) / 2, (y1 - y0) / 2, TABLE_THICKNESS / 2],
            [(x0 + x1) / 2, (y0 + y1) / 2, -TABLE_THICKNESS / 2],
            mass=0.0,
            color=(0.75, 0.6, 0.45, 1),
        )
        self.path = paths.from_spec(spec.path, start_offset, self.path_rng, ROBOT_BASE_XY[spec.robot])
        self.base = base_motion(spec)
        self.t = self._start_time()
        self.carrier = make_carrier(c, self.path, spec, self.dt)
        self.surface_z = spec.scene.belt_height
        self.grasp = object_grasp(spec)
        self.rest_quat, self.rest_z = rest_pose(spec.object)
        self.object = self._place_object() if self.with_object else None
        self.model = robot_model(spec.robot, spec.arm.torso_height)
        a = spec.arm
        offset, floating = self.base.offset(self.t), self.base.moves
        self.arm = Arm(
            c,
            self.model,
            a.velocity_scale,
            a.acceleration_scale,
            visual=self.visual,
            dt=self.dt,
            base_offset=offset,
            floating=floating,
        )
        self.platform = Platform(c, self.arm.body, self.base, self.t, self.dt) if floating else None
        c.setCollisionFilterPair(self.arm.body, self.table, -1, -1, 0)
        self._built = c.saveState()  # what restart() restores

    def _start_time(self) -> float:
        """The world's first instant (s): the carrier's ramp starts, or the base leaves rest, whichever is first."""
        return min(self.path.profile.start_time, self.base.start_time)

    def _object_start(self) -> tuple[list[float], tuple]:
        """The object's pose at the path's start: position on the carrier (m) and quaternion (its rest pose)."""
        x, y = self.path.position(self.t)
        heading = float(self.path.heading(self.t))
        if self.spec.object.shape == "cube":
            # A cube looks the same every quarter turn; the remainder also avoids an exact ±90° yaw, at which
            # Bullet's box-box contact on the belt makes the cube creep 0.3 % fast and sink 0.6 mm.
            yaw = math.remainder(heading, math.pi / 2)
            z = self.surface_z + self.spec.object.size / 2
            return [float(x), float(y), z], self.client.getQuaternionFromEuler([0, 0, yaw])
        # laid narrow side across the motion (grasp.start_yaw); a turn of π/2 ± 1e-4 rad keeps clear of the box
        # contact's creep at exactly ±90°, as the cube does
        yaw = start_yaw(heading, self.grasp) if isinstance(self.grasp, Grasp) else 0.0
        if abs(abs(yaw) - math.pi / 2) < 1e-4:
            yaw += 1e-4
        quat = self.client.multiplyTransforms(
            [0, 0, 0], self.client.getQuaternionFromEuler([0, 0, yaw]), [0, 0, 0], self.rest_quat
        )[1]
        return [float(x), float(y), self.surface_z + self.rest_z], quat

    def _place_object(self) -> int:
        position, quat = self._object_start()
        return model_of(self.spec.object.shape).create(self.client, self.spec.object, position, quat)

    def restart(
        self, spec: ExperimentSpec, start_offset: float = 0.0, path_rng: np.random.Generator | None = None
    ) -> None:
        """Make this world what `World(spec, start_offset, path_rng=path_rng)` would build, for a spec that differs
        from the one it was built with at most outside the sections that shape it (env.world_key): every body back
        in its built state (restoreState), then the path (its pose and profile drawn anew), the carrier and the
        object at the new start."""
        self._drop_contacts()
        self.client.restoreState(self._built)
        self.spec, self.path_rng = spec, path_rng
        self.path = paths.from_spec(spec.path, start_offset, path_rng, ROBOT_BASE_XY[spec.robot])
        self.t = self._start_time()
        self.carrier.restart(self.path)
        if self.platform is not None:
            self.platform.restart(self.t)
        self.arm.clear()
        self.grasp = object_grasp(spec)  # the gripper, which the grasp depends on, may differ
        if self.object is not None:
            position, quat = self._object_start()
            self.client.resetBasePositionAndOrientation(self.object, position, built_orientation(self.client, quat))

    def _drop_contacts(self) -> None:
        """Let Bullet forget the contacts of the last trial. It keeps contact manifolds across restoreState: a contact
        whose two bodies are restored to the same relative pose (an object that ended riding its carrier plate) keeps
        its points and their warm-start impulses, and the next trial is no longer that of a new world. Moving the
        object and the arm far from everything and running the narrowphase once drops every such point."""
        c = self.client
        if self.object is not None:
            c.resetBasePositionAndOrientation(self.object, [0.0, 0.0, 1000.0], [0, 0, 0, 1])
        c.resetBasePositionAndOrientation(self.arm.body, [0.0, 0.0, -1000.0], [0, 0, 0, 1])
        c.performCollisionDetection()

    # -- stepping -------------------------------------------------------------------------------------------

    def step(self, n: int = 1) -> None:
        """Advance n physics steps: carrier and arm targets for each step, then the step itself. `physics_s` adds up
        the wall time (s) of the steps themselves (stepSimulation): the physics limit of what runs here."""
        clock, physics = time.perf_counter, 0.0
        platform = self.platform
        for _ in range(n):
            self.carrier.update(self.t)
            if platform is not None:
                platform.update(self.t)
            self.arm.command(self.t + self.dt)
            start = clock()
            self.client.stepSimulation()
            physics += clock() - start
            self.t += self.dt
        self.physics_s += physics
        self.check()

    def run_until(self, t_end: float, step=None) -> None:
        """Step until sim time reaches t_end (s): in one batch, or by calling `step()` (a caller's own step with
        bookkeeping) until then."""
        if step is None:
            n = int(np.ceil((t_end - self.t) / self.dt - 1e-9))
            if n > 0:
                self.step(n)
            return
        while self.t < t_end - 1e-9:
            step()

    def check(self) -> None:
        """Raise WorldError when the object's state is non-finite or it has left the table."""
        if self.object is None:
            return
        pos, quat = self.client.getBasePositionAndOrientation(self.object)
        if not all(map(math.isfinite, pos + quat)):
            raise WorldError("diverged", f"non-finite object state at t = {self.t:.3f} s")
        (x0, x1), (y0, y1) = self.spec.scene.table_x, self.spec.scene.table_y
        if pos[2] < -0.2 or not (x0 - 0.2 <= pos[0] <= x1 + 0.2 and y0 - 0.2 <= pos[1] <= y1 + 0.2):
            raise WorldError("out_of_workspace", f"object at {np.round(pos, 3).tolist()} at t = {self.t:.3f} s")

    # -- state ---------------------------------------------------------------------------------------------

    def object_state(self) -> ObjectState:
        """`yaw` is the object frame's (the rest pose turned about z): the body's yaw for shapes that rest as built."""
        pos, quat = self.client.getBasePositionAndOrientation(self.object)
        vel, _ = self.client.getBaseVelocity(self.object)
        if self.rest_quat == (0.0, 0.0, 0.0, 1.0):
            yaw = self.client.getEulerFromQuaternion(quat)[2]
        else:
            m = quaternion_matrix(quat) @ quaternion_matrix(self.rest_quat).T
            yaw = math.atan2(m[1, 0], m[0, 0])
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

    def arm_contacts(self) -> dict[int, str]:
        """Every body the arm touches now, with the name of the first arm link touching it (as arm_touches names
        it), from one contact query."""
        out: dict[int, str] = {}
        for contact in self.client.getContactPoints(self.arm.body):
            if contact[2] not in out:
                out[contact[2]] = self.arm.link_name(contact[3])
        return out

    def save(self) -> int:
        return self.client.saveState()

    def restore(self, state: int, t: float) -> None:
        self.client.restoreState(state)
        self.t = t

    def perception(self):
        """The copy of this world that the perception camera renders (dgrasp/sim/perception.py), synced to now."""
        if self._perception is None:
            from dgrasp.sim.perception import PerceptionScene

            self._perception = PerceptionScene(self)
        self._perception.sync(self)
        return self._perception

    def close(self) -> None:
        if getattr(self, "_perception", None) is not None:
            self._perception.close()
            self._perception = None
        if getattr(self, "client", None) is not None:
            self.client.disconnect()
            self.client = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
