"""Frames for pictures and animations: a World's client rendered by TinyRenderer from a camera preset.

This is the only part of rendering that touches PyBullet; dgrasp/render/ draws the overlays and writes the files.
Rendering reads the scene and never changes it (getCameraImage does not step or move anything).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dgrasp.errors import checked_frame_size
from dgrasp.sim.camera import PRESETS, Camera, CameraPose

# The overview of scene.png: further back than "oblique", so that the side (perception) camera is in the picture.
OVERVIEW = CameraPose(eye=(1.2, -1.9, 1.2), target=(0.7, 0.0, 0.2), fov=42.0)


def camera_pose(preset: str, width: int, height: int) -> CameraPose:
    """The pose of a preset (dgrasp/sim/camera.py PRESETS, or "overview") rendered at width × height pixels (each
    within dgrasp.errors.FRAME_SIDE_PX: TinyRenderer divides by zero or aborts outside it)."""
    poses = {**PRESETS, "overview": OVERVIEW}
    if preset not in poses:
        raise ValueError(f"camera preset {preset!r}: expected one of {', '.join(PRESETS)}")
    width, height = checked_frame_size((width, height), "frame size")
    return dataclasses.replace(poses[preset], width=width, height=height)


class FrameCamera:
    """Renders RGB frames of whichever client it is given, from one pose.

    The camera is bound to a client on first use and rebound when the client changes (each trial has its own).
    `view` and `projection` are the 4 × 4 matrices (numpy, row-major: point_clip = projection @ view @ point).
    """

    def __init__(self, pose: CameraPose):
        self.pose = pose
        self._camera: Camera | None = None
        self._client = None

    def _bind(self, client) -> Camera:
        if self._camera is None or client is not self._client:
            self._camera, self._client = Camera(client, self.pose), client
        return self._camera

    def matrices(self, client) -> tuple[np.ndarray, np.ndarray]:
        """(view, projection), each a 4 × 4 array; PyBullet's column-major lists reshaped."""
        camera = self._bind(client)
        view = np.asarray(camera.view, dtype=float).reshape(4, 4, order="F")
        projection = np.asarray(camera.projection, dtype=float).reshape(4, 4, order="F")
        return view, projection

    def capture(self, client) -> np.ndarray:
        """An (H, W, 3) uint8 RGB frame of the client's scene now."""
        return np.ascontiguousarray(self._bind(client).capture(rgb=True).rgb)
