"""What a fixed pinhole camera can see (pure numpy): whether points lie inside its view frustum, the frustum of
PyBullet's computeViewMatrix (eye, target, up) and computeProjectionMatrixFOV (vertical field of view, aspect,
near and far planes). Used before any trial to refuse a camera that can never see the object's path."""

from __future__ import annotations

import math

import numpy as np


def in_view(points, eye, target, up, fov_deg: float, aspect: float, near: float, far: float, radius: float = 0.0):
    """A boolean per point (N, 3) (m, table frame): whether a sphere of `radius` (m) about it reaches into the
    frustum (a conservative test: a point near a corner may pass without being seen). Non-finite geometry sees
    nothing."""
    with np.errstate(invalid="ignore", over="ignore"):
        return _in_view(
            np.asarray(points, dtype=float).reshape(-1, 3), eye, target, up, fov_deg, aspect, near, far, radius
        )


def _in_view(p, eye, target, up, fov_deg, aspect, near, far, radius):
    eye, target, up = (np.asarray(v, dtype=float) for v in (eye, target, up))
    forward = target - eye
    side = np.cross(forward, up)
    if not (np.isfinite(forward).all() and np.linalg.norm(forward) > 0 and np.linalg.norm(side) > 0):
        return np.zeros(len(p), dtype=bool)
    forward = forward / np.linalg.norm(forward)
    side = side / np.linalg.norm(side)
    true_up = np.cross(side, forward)
    d = p - eye
    z, x, y = d @ forward, d @ side, d @ true_up  # camera frame: z along the view
    ty = math.tan(math.radians(fov_deg) / 2)
    tx = ty * aspect
    # signed distances to the four side planes |x| = z·tx, |y| = z·ty (positive outside), and to near / far
    out_x = (np.abs(x) - z * tx) / math.sqrt(1 + tx * tx)
    out_y = (np.abs(y) - z * ty) / math.sqrt(1 + ty * ty)
    return (out_x <= radius) & (out_y <= radius) & (z >= near - radius) & (z <= far + radius)
