"""Where an object's centre is, from where its top face appears: views of the object's own model, rendered once.

The camera locates the centre of an object's top face (dgrasp/sim/camera.py). That is the centre of a cube, but for
an object whose top is not above its centre of mass (a duck's head, a bar standing on a base) it is centimetres
off. Before its first frame of such an object, the camera renders the object alone at the point it looks at, at
VIEW_YAWS yaws of a whole turn, in the perception copy: each view gives the top face's offset from the body's origin
and the view's signature (Sighting.signature: where the top face lies among the visible points, and their spread).
A frame's sighting takes the offset of the view whose signature is nearest its own. The yaw is read the same way:
each view says how the long axis of its visible points lies to the body's yaw, so a sighting's gives the yaw, where
the top face's axis would not (a duck's head is not shaped like the duck). Views are kept per process for each
object and camera pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dgrasp.planning.grasp import covariance_axis

VIEW_YAWS = 36  # views over a whole turn, 10° apart

_VIEWS: dict[tuple, ObjectViews | None] = {}


@dataclass(frozen=True)
class ObjectViews:
    """`offsets` (n, 2): each view's top-face centre minus the body's origin (m, table frame); `signatures` (n, 5)
    the views' Sighting.signature; `axes` (n,) the long axis of each view's visible points minus the body's yaw (rad,
    mod π; NaN where they show none); `eye` the camera's (x, y) and `bearing` the direction from it to where the views
    were rendered (rad)."""

    offsets: np.ndarray
    signatures: np.ndarray
    axes: np.ndarray
    eye: tuple[float, float]
    bearing: float

    def match(self, sighting) -> tuple[int, float]:
        """The view nearest a sighting, and the turn (rad) by which the camera sees the object there as that view:
        an object elsewhere is seen from another bearing, so the sighting's signature is turned back before it is
        matched."""
        x, y = sighting.position[:2]
        turn = math.atan2(y - self.eye[1], x - self.eye[0]) - self.bearing
        return int(np.argmin(np.linalg.norm(self.signatures - turned(sighting.signature, -turn), axis=1))), turn

    def pose(self, sighting) -> tuple[np.ndarray, float]:
        """The body's origin (m, table frame; z as the sighting's) and yaw (rad, mod π) from a sighting of the object,
        by the nearest view: its top-face centre less that view's offset, turned as the view is; and the long axis
        of its visible points less that view's (NaN when either shows none: a disc seen from above)."""
        nearest, turn = self.match(sighting)
        centre = np.array(sighting.position, dtype=float)
        centre[:2] -= _rotation(turn) @ self.offsets[nearest]
        return centre, float(math.remainder(spread_axis(sighting.signature) - self.axes[nearest], math.pi))


def spread_axis(signature: np.ndarray) -> float:
    """The long axis (rad, mod π, table frame) of a Sighting.signature's spread of visible points (grasp.py's
    covariance_axis)."""
    xx, xy, yy = signature[2:]
    return covariance_axis(np.array([[xx, xy], [xy, yy]]))


def turned(signature: np.ndarray, angle: float) -> np.ndarray:
    """A Sighting.signature as it would be with the scene turned by `angle` (rad) about z."""
    r = _rotation(angle)
    xx, xy, yy = signature[2:]
    cov = r @ np.array([[xx, xy], [xy, yy]]) @ r.T
    return np.array([*(r @ signature[:2]), cov[0, 0], cov[0, 1], cov[1, 1]])


def _rotation(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def object_views(world, camera, surfaces) -> ObjectViews | None:
    """The views of `world`'s object through `camera` (rendered in the world's perception copy, the arm hidden);
    None when the camera sees none of them."""
    key = (world.spec.object.model_dump_json(), camera.pose, world.surface_z)
    if key not in _VIEWS:
        _VIEWS[key] = _render_views(world, camera, surfaces)
    return _VIEWS[key]


def _render_views(world, camera, surfaces) -> ObjectViews | None:
    scene = world.perception()
    c = scene.client
    x, y = camera.pose.target[:2]
    z = world.surface_z + world.rest_z
    offsets, signatures, axes = [], [], []
    with scene.arm_hidden():
        for k in range(VIEW_YAWS):
            yaw = 2 * math.pi * k / VIEW_YAWS
            turn = c.getQuaternionFromEuler([0.0, 0.0, yaw])
            c.resetBasePositionAndOrientation(
                world.object, [x, y, z], c.multiplyTransforms([0, 0, 0], turn, [0, 0, 0], world.rest_quat)[1]
            )
            frame = camera.capture(rgb=False)
            sighting = camera.locate(frame, world.object, world.spec.object.size, surfaces, signature=True)
            if sighting.position is None:
                continue
            offsets.append(np.asarray(sighting.position[:2]) - (x, y))
            signatures.append(sighting.signature)
            axes.append(math.remainder(spread_axis(sighting.signature) - yaw, math.pi))
    world.perception()  # back to the world's poses
    if not offsets:  # the camera does not see its target: sightings stay as located
        return None
    ex, ey = camera.pose.eye[:2]
    bearing = math.atan2(y - ey, x - ex)
    return ObjectViews(np.array(offsets), np.array(signatures), np.array(axes), (ex, ey), bearing)
