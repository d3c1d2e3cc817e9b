"""The objects a trial can grasp, one class per `object.shape`, chosen through the registry (kind "object").

Each says what its collision shape is (vertices in the body frame, for grasp synthesis: dgrasp/grasp.py) and how
to create its body. An object rests on the carrier before observation starts: shapes that may tip (meshes) are
settled once per process in a private client on a flat floor, and every trial places the object in that rest
pose, at rest; the object frame is the rest pose with its yaw taken out (dgrasp/grasp.py).
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from abc import ABC, abstractmethod
from pathlib import Path

import numpy as np
import pybullet as pb
import pybullet_data

from dgrasp import registry
from dgrasp.planning.grasp import (
    CLEARANCE,
    Grasp,
    Load,
    Ungraspable,
    pad_height,
    quaternion_matrix,
    synthesize,
    too_heavy,
)
from dgrasp.sim.arm import new_client
from dgrasp.spec.object_section import ObjectSpec, mesh_urdf

CYLINDER_SIDES = 64  # polygon standing for a cylinder's hull
SETTLE_S = 1.5  # s of physics for a mesh object to come to rest on the floor
SETTLE_DROP = 0.002  # m above the floor a mesh object is released from
# A settled pose can be a balance the carrier's start topples (random_urdf 146, a slab on its 19 mm edge, fell over
# 0.5 s after the belt started, and every grasp planned for it upright missed): each settled pose is probed by a
# spin about each horizontal axis; one it does not come back from is left for where the object ends up.
PROBE_SPIN = 1.0  # rad/s about a horizontal axis (146 topples at 1; of 15 others probed, none at 2)
PROBE_S = 1.5  # s of physics after a probe
PROBE_TURN = math.radians(5.0)  # rad: a probed pose whose up axis ends this far off did not come back
PROBE_ROUNDS = 3  # settled poses probed at most
COLOR = (0.85, 0.15, 0.1, 1)


class ObjectModel(ABC):
    """One shape. `vertices(obj)`: its collision shape's vertices in the body frame (m); `create(client, obj,
    position, quat)`: the body, with the spec's mass and friction."""

    symmetric = False  # four-fold footprint: any quarter turn grasps it
    settles = False  # may come to rest in another orientation than it is created in

    @abstractmethod
    def vertices(self, obj) -> np.ndarray: ...

    def parts(self, obj) -> list[np.ndarray]:
        """The convex pieces of the collision shape (body frame, m): one for a primitive."""
        return [self.vertices(obj)]

    @abstractmethod
    def create(self, client, obj, position, quat) -> int: ...


class Box(ObjectModel):
    def half_extents(self, obj) -> list[float]:
        return [d / 2 for d in obj.dims]

    def vertices(self, obj) -> np.ndarray:
        h = np.asarray(self.half_extents(obj))
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h

    def create(self, client, obj, position, quat) -> int:
        half = self.half_extents(obj)
        shape = client.createCollisionShape(pb.GEOM_BOX, halfExtents=half)
        visual = client.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=list(COLOR))
        return _with_dynamics(client, client.createMultiBody(obj.mass, shape, visual, position, quat), obj)


class Cube(Box):
    symmetric = True

    def half_extents(self, obj) -> list[float]:
        return [obj.size / 2] * 3


class Cylinder(ObjectModel):
    def vertices(self, obj) -> np.ndarray:
        a = np.linspace(0.0, 2 * np.pi, CYLINDER_SIDES, endpoint=False)
        ring = np.stack([obj.radius * np.cos(a), obj.radius * np.sin(a)], axis=1)
        return np.concatenate([np.c_[ring, np.full(len(a), z)] for z in (-obj.height / 2, obj.height / 2)])

    def create(self, client, obj, position, quat) -> int:
        shape = client.createCollisionShape(pb.GEOM_CYLINDER, radius=obj.radius, height=obj.height)
        visual = client.createVisualShape(pb.GEOM_CYLINDER, radius=obj.radius, length=obj.height, rgbaColor=COLOR)
        return _with_dynamics(client, client.createMultiBody(obj.mass, shape, visual, position, quat), obj)


class Mesh(ObjectModel):
    """A URDF whose base link's collision shape is one mesh (OBJ), scaled by `object.scale`."""

    settles = True

    def urdf_path(self, obj) -> Path:
        return mesh_urdf(obj.urdf) or Path(pybullet_data.getDataPath()) / obj.urdf

    def vertices(self, obj) -> np.ndarray:
        return np.concatenate(self.parts(obj))

    def parts(self, obj) -> list[np.ndarray]:
        """The OBJ's objects (`o` groups), each a convex piece of PyBullet's compound collision shape."""
        return [p * obj.scale for p in urdf_vertices(self.urdf_path(obj))]

    def create(self, client, obj, position, quat) -> int:
        body = client.loadURDF(str(self.urdf_path(obj)), position, quat, globalScaling=obj.scale)
        # loadURDF places the link frame; the body's pose is its inertial frame's, as a reused world resets it
        client.resetBasePositionAndOrientation(body, position, built_orientation(client, quat))
        v = self.vertices(obj)
        e = v.max(axis=0) - v.min(axis=0)  # the URDFs' inertias are placeholders: those of the bounding box
        inertia = obj.mass / 12 * np.array([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2])
        client.changeDynamics(body, -1, mass=obj.mass, localInertiaDiagonal=inertia.tolist())
        return _with_dynamics(client, body, obj)


class RandomUrdf(Mesh):
    """One of pybullet_data's 1000 procedurally generated objects, random_urdfs/NNN/NNN.urdf."""

    def urdf_path(self, obj) -> Path:
        return Path(pybullet_data.getDataPath()) / "random_urdfs" / f"{obj.index:03d}" / f"{obj.index:03d}.urdf"


@functools.cache
def model_of(shape: str) -> ObjectModel:
    """The model that builds `object.shape`, as the registry names it (kind "object")."""
    return registry.load("object", shape)()


def built_orientation(client, quat) -> tuple[float, float, float, float]:
    """The orientation a body created at `quat` holds: createMultiBody stores it through a rotation matrix
    (btMatrix3x3::getRotation, double precision), resetBasePositionAndOrientation as given, and the two differ in the
    last bits for about half of all yaws. Passing a pose through this makes a reset body equal a new one."""
    m = client.getMatrixFromQuaternion(quat)  # row-major 3 x 3
    trace = m[0] + m[4] + m[8]
    q = [0.0, 0.0, 0.0, 0.0]
    if trace > 0.0:
        s = math.sqrt(trace + 1.0)
        q[3] = s * 0.5
        s = 0.5 / s
        q[0], q[1], q[2] = (m[7] - m[5]) * s, (m[2] - m[6]) * s, (m[3] - m[1]) * s
        return tuple(q)
    i = (2 if m[4] < m[8] else 1) if m[0] < m[4] else (2 if m[0] < m[8] else 0)
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(m[4 * i] - m[4 * j] - m[4 * k] + 1.0)
    q[i] = s * 0.5
    s = 0.5 / s
    q[3] = (m[3 * k + j] - m[3 * j + k]) * s
    q[j] = (m[3 * j + i] + m[3 * i + j]) * s
    q[k] = (m[3 * k + i] + m[3 * i + k]) * s
    return tuple(q)


def _with_dynamics(client, body: int, obj) -> int:
    client.changeDynamics(body, -1, lateralFriction=obj.friction, spinningFriction=0.001, rollingFriction=0.0)
    return body


def urdf_vertices(path: Path) -> list[np.ndarray]:
    """The vertices (m) of a URDF base link's collision meshes in the body frame PyBullet uses (the inertial frame),
    each mesh scaled and placed by its origin: one array per object (`o` group) of each OBJ."""
    link = ET.parse(path).getroot().find("link")
    inertial = _origin(link.find("inertial"))[0]
    out = []
    for collision in link.findall("collision"):
        mesh = collision.find("geometry/mesh")
        if mesh is None:
            continue
        scale = np.array([float(s) for s in mesh.get("scale", "1 1 1").split()])
        xyz, rotation = _origin(collision)
        for v in obj_vertices(path.parent / mesh.get("filename")):
            out.append((v * scale) @ rotation.T + xyz - inertial)
    if not out:
        raise ValueError(f"{path}: no collision mesh in its first link")
    return out


def _origin(element) -> tuple[np.ndarray, np.ndarray]:
    origin = element.find("origin") if element is not None else None
    xyz = np.array([float(s) for s in origin.get("xyz", "0 0 0").split()]) if origin is not None else np.zeros(3)
    r, p, y = [float(s) for s in origin.get("rpy", "0 0 0").split()] if origin is not None else (0.0, 0.0, 0.0)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return xyz, rz @ ry @ rx


def obj_vertices(path: Path) -> list[np.ndarray]:
    """The vertices of a Wavefront OBJ file (its `v x y z` lines), one array per object (`o` line)."""
    groups: list[list] = [[]]
    for line in path.read_text().splitlines():
        if line.startswith("o ") and groups[-1]:
            groups.append([])
        elif line.startswith("v "):
            groups[-1].append(line.split()[1:4])
    return [np.array(g, dtype=float) for g in groups if g]


def floor_client():
    """A private client stepping at 240 Hz with gravity and a flat floor whose top is z = 0: where objects settle."""
    client = new_client()
    client.setGravity(0, 0, -9.81)
    client.setTimeStep(1 / 240)
    floor = client.createCollisionShape(pb.GEOM_BOX, halfExtents=[1, 1, 0.05])
    client.createMultiBody(0, floor, -1, [0, 0, -0.05])
    return client


@functools.lru_cache(maxsize=64)
def _rest(obj_json: str, shape: str) -> tuple[tuple[float, ...], float]:
    obj = ObjectSpec.model_validate_json(obj_json)
    model = model_of(shape)
    if not model.settles:
        return (0.0, 0.0, 0.0, 1.0), float(-model.vertices(obj)[:, 2].min())
    client = floor_client()
    try:
        z0 = float(-model.vertices(obj)[:, 2].min()) + SETTLE_DROP
        body = model.create(client, obj, [0, 0, z0], [0, 0, 0, 1])
        for _ in range(int(SETTLE_S * 240)):
            client.stepSimulation()
        pos, quat = _stable_pose(client, body)
    finally:
        client.disconnect()
    m = quaternion_matrix(quat)
    yaw = math.atan2(m[1, 0], m[0, 0])
    untwisted = pb.getQuaternionFromEuler([0, 0, -yaw])
    q = pb.multiplyTransforms([0, 0, 0], untwisted, [0, 0, 0], quat)[1]
    return tuple(float(c) for c in q), float(pos[2])


def _stable_pose(client, body) -> tuple[tuple, tuple]:
    """The settled body's pose (position, quaternion), or, when a probe spin (PROBE_SPIN about ±x, ±y) turns its up
    axis by PROBE_TURN or more, the pose it then settles in, probed again (PROBE_ROUNDS poses at most)."""
    pos, quat = client.getBasePositionAndOrientation(body)
    for _ in range(PROBE_ROUNDS):
        toppled = _probe(client, body, pos, quat)
        if toppled is None:
            break
        pos, quat = toppled
    return pos, quat


def _probe(client, body, pos, quat) -> tuple[tuple, tuple] | None:
    """Where the body at rest at (pos, quat) ends PROBE_S after the first probe spin it does not come back from, or
    None when it comes back from all four. The body is left at (pos, quat) at rest."""
    up = quaternion_matrix(quat)[:, 2]
    out = None
    for axis in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)):
        client.resetBasePositionAndOrientation(body, pos, quat)
        client.resetBaseVelocity(body, [0, 0, 0], [PROBE_SPIN * a for a in axis])
        for _ in range(int(PROBE_S * 240)):
            client.stepSimulation()
        moved = client.getBasePositionAndOrientation(body)
        if math.acos(min(1.0, float(quaternion_matrix(moved[1])[:, 2] @ up))) >= PROBE_TURN:
            out = moved
            break
    client.resetBasePositionAndOrientation(body, *(out or (pos, quat)))
    client.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])
    return out


def rest_pose(obj) -> tuple[tuple[float, ...], float]:
    """The object's rest orientation with zero yaw (quaternion x, y, z, w) and its body origin's height above the
    surface it rests on (m)."""
    return _rest(obj.model_dump_json(), obj.shape)


def rest_vertices(obj) -> np.ndarray:
    """The collision shape's vertices in the object frame (the rest pose, yaw zero), the body origin at 0 (m)."""
    return np.concatenate(rest_parts(obj))


def rest_parts(obj) -> list[np.ndarray]:
    """The collision shape's convex pieces in the object frame (m)."""
    quat, _ = rest_pose(obj)
    rotation = quaternion_matrix(quat)
    return [p @ rotation.T for p in model_of(obj.shape).parts(obj)]


def object_grasp(spec) -> Grasp | Ungraspable:
    """The grasp that dgrasp/grasp.py synthesises for the spec's object and gripper, or why there is none."""
    return _grasp(spec.object.model_dump_json(), spec.gripper.model_dump_json())


def pad_z(spec) -> float | None:
    """The finger pads' height above the carrier for the spec's object (m; None for the cube, whose rule is the
    spec's): it does not depend on the gripper."""
    obj = spec.object
    return None if model_of(obj.shape).symmetric else pad_height(rest_vertices(obj))


@functools.lru_cache(maxsize=64)
def _grasp(obj_json: str, gripper_json: str) -> Grasp | Ungraspable:
    from dgrasp.spec.schema import GripperSpec

    obj, g = ObjectSpec.model_validate_json(obj_json), GripperSpec.model_validate_json(gripper_json)
    heavy = too_heavy(obj.mass, obj.friction, g.force)
    if heavy:
        return Ungraspable(heavy)
    symmetric = model_of(obj.shape).symmetric  # the cube keeps its own rule: an edge under the opening (the spec's)
    clearance = 0.0 if symmetric else CLEARANCE
    parts = rest_parts(obj)
    load = Load(obj.mass, obj.friction, g.force)  # how well each direction's pads hold it ranks them
    return synthesize(np.concatenate(parts), g.max_opening, clearance, symmetric=symmetric, parts=parts, load=load)
