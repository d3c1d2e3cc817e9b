"""An RGB-D camera in the World's client (TinyRenderer, headless) and the object's position from its images.

The object is found by its segmentation mask; its pixels are lifted to the table frame through the depth buffer
and the inverse of projection × view (PyBullet's matrices are column-major). The centre is the centroid of the
top face (the lifted points within TOP_BAND of the highest), minus half the object's height: the mean of all
visible points is biased by millimetres to centimetres towards the camera. A frame in which the object is out
of view, cut by the image border, or touched by another body's pixels (occluded, e.g. by the arm) yields no
observation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb

TOP_BAND = 0.002  # lifted points this close to the highest belong to the top face (m)
MIN_PIXELS = 12  # fewer object pixels than this: not seen


@dataclass(frozen=True)
class CameraPose:
    """Where a camera is and what it sees: eye and target in the table frame (m), vertical field of view (deg),
    image size (px) and clipping planes (m)."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    fov: float = 60.0
    width: int = 320
    height: int = 240
    near: float = 0.05
    far: float = 4.0
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)


# Presets. "side" looks across the belt from the far side of the table, 0.7 m up (lower, the top face is seen so
# obliquely that one pixel row is 8 mm of it); "head" sits on a mast above the robot base looking down at the belt,
# egocentric like the Fetch's head camera (the parked arm hides the belt's middle from it); "top" (the robot at the
# top of the image) and "oblique" (a three-quarter view from across the belt, 0.55 m along it, that frames robot,
# belt and cube at 4:3) are for pictures and animations (dgrasp render).
PRESETS: dict[str, CameraPose] = {
    "side": CameraPose(eye=(1.35, 0.0, 0.7), target=(0.6, 0.0, 0.04)),
    "head": CameraPose(eye=(0.3, 0.0, 1.2), target=(0.6, 0.0, 0.04)),
    "top": CameraPose(eye=(0.35, 0.0, 1.45), target=(0.35, 0.0, 0.0), up=(-1.0, 0.0, 0.0)),
    "oblique": CameraPose(eye=(1.6, -0.55, 0.85), target=(0.4, 0.1, 0.18), fov=52.0),
}


@dataclass(frozen=True)
class Frame:
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) depth buffer in [0, 1]
    segmentation: np.ndarray  # (H, W) body id per pixel (-1: background)


@dataclass(frozen=True)
class Sighting:
    """What one frame says about the object: its centre (m, table frame) or None, and why not."""

    position: np.ndarray | None
    pixels: int
    reason: str = ""


class Camera:
    """A pinhole camera rendering a World's client. Matrices are computed once; `capture()` renders a frame."""

    def __init__(self, client, pose: CameraPose):
        self.client, self.pose = client, pose
        self.view = client.computeViewMatrix(list(pose.eye), list(pose.target), list(pose.up))
        self.projection = client.computeProjectionMatrixFOV(pose.fov, pose.width / pose.height, pose.near, pose.far)
        pv = np.asarray(self.projection).reshape(4, 4, order="F") @ np.asarray(self.view).reshape(4, 4, order="F")
        self.unproject = np.linalg.inv(pv)

    def capture(self, rgb: bool = True) -> Frame:
        w, h = self.pose.width, self.pose.height
        _, _, color, depth, seg = self.client.getCameraImage(
            w, h, self.view, self.projection, renderer=pb.ER_TINY_RENDERER
        )
        color = np.asarray(color, dtype=np.uint8).reshape(h, w, 4)[..., :3] if rgb else np.empty((0, 0, 3), np.uint8)
        depth = np.asarray(depth, dtype=np.float64).reshape(h, w)
        seg = np.asarray(seg, dtype=np.int64).reshape(h, w)
        body = np.where(seg >= 0, seg & ((1 << 24) - 1), -1)
        return Frame(color, depth, body)

    def lift(self, v: np.ndarray, u: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Pixels (row v, column u) with depth-buffer values to table-frame points (N, 3)."""
        w, h = self.pose.width, self.pose.height
        ndc = np.stack([2.0 * u / w - 1.0, 1.0 - 2.0 * (v + 1) / h, 2.0 * depth - 1.0, np.ones_like(depth)], axis=0)
        world = self.unproject @ ndc
        return (world[:3] / world[3]).T

    def locate(self, frame: Frame, body: int, size: float, surfaces: tuple[int, ...] = ()) -> Sighting:
        """The object's centre from a frame (see the module docstring), or a reason it is not seen. `surfaces` are
        the bodies the object may rest on or stand before (table, carrier): bordering them is not occlusion."""
        mask = frame.segmentation == body
        n = int(mask.sum())
        if n < MIN_PIXELS:
            return Sighting(None, n, "out of view")
        if mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any():
            return Sighting(None, n, "cut by the image border")
        if _occluded(frame, mask, surfaces):
            return Sighting(None, n, "occluded")
        v, u = np.nonzero(mask)
        points = self.lift(v.astype(float), u.astype(float), frame.depth[mask])
        top = points[:, 2] > points[:, 2].max() - TOP_BAND
        # each pixel stands for an area of the face ∝ its squared distance: weight by it, or nearer parts dominate
        weight = np.sum((points[top] - np.asarray(self.pose.eye)) ** 2, axis=1)
        centre = np.average(points[top], axis=0, weights=weight)
        centre[2] -= size / 2
        return Sighting(centre, n)


def _occluded(frame: Frame, mask: np.ndarray, surfaces: tuple[int, ...]) -> bool:
    """Whether a body other than the object's surfaces borders its mask and is nearer the camera than the object:
    it may hide part of it."""
    grown = mask.copy()
    grown[1:] |= mask[:-1]
    grown[:-1] |= mask[1:]
    grown[:, 1:] |= mask[:, :-1]
    grown[:, :-1] |= mask[:, 1:]
    ring = grown & ~mask
    seg = frame.segmentation[ring]
    other = (seg >= 0) & ~np.isin(seg, surfaces)
    return bool(np.any(frame.depth[ring][other] < frame.depth[mask].max()))


def camera_pose(observer) -> CameraPose:
    """The CameraPose of a spec's observer section: its preset, with eye, target, fov and size applied."""
    base = PRESETS[observer.camera]
    return CameraPose(
        eye=tuple(observer.eye) if observer.eye is not None else base.eye,
        target=tuple(observer.target) if observer.target is not None else base.target,
        fov=observer.fov,
        width=observer.width,
        height=observer.height,
        near=base.near,
        far=base.far,
        up=base.up,
    )
