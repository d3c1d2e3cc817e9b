"""An RGB-D camera (TinyRenderer, headless) and the object's position from its images.

The object is found by its segmentation mask; its pixels are lifted to the table frame through the depth buffer
and the inverse of projection × view (PyBullet's matrices are column-major). The centre is the centroid of the
top face (the lifted points within TOP_BAND of the highest), minus half the object's height: the mean of all
visible points is biased by millimetres to centimetres towards the camera. The top face's centre is the body's
centre for a cube; for other shapes the observer takes the offset of its top off its views (dgrasp/sim/views.py).
A frame in which the object is out of view, cut by the image border, or touched by another body's pixels (occluded,
e.g. by the arm) yields no observation.

A frame may cover a `Window` of the image only: a narrow frustum (the projection cropped to the window) rendered
at the image's own pixel density, so that its pixels are the full frame's pixels there and cost a fraction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb

from dgrasp.planning.grasp import principal_axis

TOP_BAND = 0.002  # lifted points this close to the highest belong to the top face (m)
MIN_PIXELS = 12  # fewer object pixels than this: not seen
SIGNATURE_SCALE = 0.02  # m: a view signature's covariance terms are divided by it, to weigh like its offsets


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
class Window:
    """A region of the image: `width` × `height` pixels from column u0 and row v0 (px)."""

    u0: int
    v0: int
    width: int
    height: int

    @property
    def pixels(self) -> int:
        return self.width * self.height


@dataclass(frozen=True)
class Frame:
    rgb: np.ndarray  # (h, w, 3) uint8
    depth: np.ndarray  # (h, w) depth buffer in [0, 1]
    segmentation: np.ndarray  # (h, w) body id per pixel (-1: background)
    window: Window | None = None  # the region of the image it covers (None: all of it)


@dataclass(frozen=True)
class Sighting:
    """What one frame says about the object: its centre (m, table frame) or None, and why not. `rough` is the mean
    of its visible points (m) whenever it has enough pixels, occluded or cut too: good enough to aim a window."""

    position: np.ndarray | None
    pixels: int
    reason: str = ""
    rough: np.ndarray | None = None
    axis: float = float("nan")  # the top face's long axis (rad, mod π, table frame); NaN when it has none
    # the top face's centre minus the visible points' mean (x, y, m) and their covariance (xx, xy, yy, m²) over
    # SIGNATURE_SCALE (m): what dgrasp/sim/views.py tells the object's views apart by
    signature: np.ndarray | None = None


class Camera:
    """A pinhole camera rendering a World's client. Matrices are computed once; `capture()` renders a frame."""

    def __init__(self, client, pose: CameraPose):
        self.client, self.pose = client, pose
        self.view = client.computeViewMatrix(list(pose.eye), list(pose.target), list(pose.up))
        self.projection = client.computeProjectionMatrixFOV(pose.fov, pose.width / pose.height, pose.near, pose.far)
        self._view = np.asarray(self.view, dtype=float).reshape(4, 4, order="F")
        self._projection = np.asarray(self.projection, dtype=float).reshape(4, 4, order="F")
        self.unproject = np.linalg.inv(self._projection @ self._view)

    def capture(self, rgb: bool = True, window: Window | None = None) -> Frame:
        """Render the image, or only `window` of it."""
        w, h = (self.pose.width, self.pose.height) if window is None else (window.width, window.height)
        projection = self.projection if window is None else self.cropped(window)
        _, _, color, depth, seg = self.client.getCameraImage(w, h, self.view, projection, renderer=pb.ER_TINY_RENDERER)
        color = np.asarray(color, dtype=np.uint8).reshape(h, w, 4)[..., :3] if rgb else np.empty((0, 0, 3), np.uint8)
        depth = np.asarray(depth, dtype=np.float64).reshape(h, w)
        seg = np.asarray(seg, dtype=np.int64).reshape(h, w)
        body = np.where(seg >= 0, seg & ((1 << 24) - 1), -1)
        return Frame(color, depth, body, window)

    def cropped(self, window: Window) -> list[float]:
        """The projection (column-major) whose `window.width` × `window.height` image is `window` of this camera's:
        NDC is scaled and shifted so that pixel (i, j) lands where pixel (u0 + i, v0 + j) does (see `lift`)."""
        W, H, w, h = self.pose.width, self.pose.height, window.width, window.height
        sx, sy = W / w, H / h
        crop = np.array(
            [
                [sx, 0.0, 0.0, sx * (1.0 - 2.0 * window.u0 / W) - 1.0],
                [0.0, sy, 0.0, 1.0 - sy + 2.0 * window.v0 / h],
                [0.0, 0.0, 1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        return (crop @ self._projection).flatten(order="F").tolist()

    def _disc(self, point, radius: float) -> tuple[float, float, float] | None:
        """Pixel (u, v) of `point` (m) and the pixel radius of a sphere of `radius` (m) about it; None if the sphere
        reaches the near plane."""
        eye = self._view @ np.array([point[0], point[1], point[2], 1.0])
        if -eye[2] - radius <= self.pose.near:
            return None
        clip = self._projection @ eye
        W, H = self.pose.width, self.pose.height
        u = (clip[0] / clip[3] + 1.0) * W / 2
        v = (1.0 - clip[1] / clip[3]) * H / 2 - 1.0
        return u, v, self._projection[1, 1] * radius / (-eye[2] - radius) * H / 2

    def window_around(self, point, radius: float) -> Window | None:
        """The square window of the image that holds a sphere of `radius` (m) about `point` (m), clipped to the
        image; None if the sphere reaches the near plane or the window is outside the image."""
        disc = self._disc(point, radius)
        if disc is None:
            return None
        u, v, r = disc
        W, H = self.pose.width, self.pose.height
        u0, v0 = max(0, int(np.floor(u - r))), max(0, int(np.floor(v - r)))
        u1, v1 = min(W, int(np.ceil(u + r)) + 1), min(H, int(np.ceil(v + r)) + 1)
        return Window(u0, v0, u1 - u0, v1 - v0) if u1 - u0 >= 3 and v1 - v0 >= 3 else None

    def may_see(self, point, radius: float, window: Window) -> bool:
        """Whether a sphere of `radius` (m) about `point` (m) may cover a pixel of `window` (True when unsure)."""
        disc = self._disc(point, radius)
        if disc is None:
            return True
        u, v, r = disc
        return (
            window.u0 - 1 - r <= u <= window.u0 + window.width + r
            and window.v0 - 1 - r <= v <= window.v0 + window.height + r
        )

    def lift(self, v: np.ndarray, u: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Pixels (row v, column u of the image) with depth-buffer values to table-frame points (N, 3)."""
        w, h = self.pose.width, self.pose.height
        ndc = np.stack([2.0 * u / w - 1.0, 1.0 - 2.0 * (v + 1) / h, 2.0 * depth - 1.0, np.ones_like(depth)], axis=0)
        world = self.unproject @ ndc
        return (world[:3] / world[3]).T

    def locate(
        self,
        frame: Frame,
        body: int,
        size: float,
        surfaces: tuple[int, ...] = (),
        min_pixels: int | None = None,
        signature: bool = False,
    ) -> Sighting:
        """The object's centre from a frame (see the module docstring), or a reason it is not seen. `surfaces` are
        the bodies the object may rest on or stand before (table, carrier): bordering them is not occlusion. A
        window frame whose object touches an edge of the window inside the image says "cut by the window". With
        `min_pixels` below MIN_PIXELS, a frame with that many object pixels has at least a `rough` position. With
        `signature`, a located object's Sighting carries its view's signature too."""
        mask = frame.segmentation == body
        n = int(mask.sum())
        if n < (MIN_PIXELS if min_pixels is None else min_pixels):
            return Sighting(None, n, "out of view")
        v, u = np.nonzero(mask)
        win = frame.window or Window(0, 0, self.pose.width, self.pose.height)
        v, u = v + win.v0, u + win.u0
        points = self.lift(v.astype(float), u.astype(float), frame.depth[mask])
        rough = points.mean(axis=0)
        if n < MIN_PIXELS:
            return Sighting(None, n, "out of view", rough)
        edges = _edges_touched(mask)
        if edges:
            inside = {"top": win.v0 > 0, "bottom": win.v0 + win.height < self.pose.height}
            inside |= {"left": win.u0 > 0, "right": win.u0 + win.width < self.pose.width}
            reason = "cut by the window" if any(inside[e] for e in edges) else "cut by the image border"
            return Sighting(None, n, reason, rough)
        if _occluded(frame, mask, surfaces):
            return Sighting(None, n, "occluded", rough)
        top = points[:, 2] > points[:, 2].max() - TOP_BAND
        # each pixel stands for an area of the face ∝ its squared distance: weight by it, or nearer parts dominate
        weight = np.sum((points[top] - np.asarray(self.pose.eye)) ** 2, axis=1)
        centre = np.average(points[top], axis=0, weights=weight)
        centre[2] -= size / 2
        axis = principal_axis(points[top], weights=weight)
        view = self._signature(points, centre) if signature else None
        return Sighting(centre, n, rough=rough, axis=axis, signature=view)

    def _signature(self, points: np.ndarray, centre: np.ndarray) -> np.ndarray:
        """Sighting.signature of a located object's visible points (N, 3) and top-face centre (m)."""
        weight = np.sum((points - np.asarray(self.pose.eye)) ** 2, axis=1)
        mean = np.average(points[:, :2], axis=0, weights=weight)
        d = points[:, :2] - mean
        cov = (d * weight[:, None]).T @ d / weight.sum()
        return np.array([*(centre[:2] - mean), cov[0, 0], cov[0, 1], cov[1, 1]]) / [1, 1, *[SIGNATURE_SCALE] * 3]


def _edges_touched(mask: np.ndarray) -> list[str]:
    """The edges of the frame that the mask touches."""
    edges = {"top": mask[0].any(), "bottom": mask[-1].any(), "left": mask[:, 0].any(), "right": mask[:, -1].any()}
    return [name for name, touched in edges.items() if touched]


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
