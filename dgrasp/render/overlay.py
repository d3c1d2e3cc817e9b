"""Overlays drawn into rendered frames with Pillow: the true path, the predicted path, the intercept, the clock.

Pixel coordinates (u, v) are Pillow's drawing coordinates: u = (x_ndc + 1)·W/2, v = (1 − y_ndc)·H/2 − 1, the inverse
of dgrasp.sim.camera.Camera.lift (measured against TinyRenderer's segmentation masks: within a pixel).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from dgrasp.trial.run import TrialResult, TrialView

PATH_DT = 0.02  # true path sample spacing (s)
PATH_AHEAD_S = 2.0  # the true and the predicted path are drawn up to the trial's end plus this (s)

# Overlay colours (RGB): chosen to stand out on the tan table, the dark belt, the grey arm and the red cube.
TRUTH = (0, 215, 255)  # cyan
PREDICTED = (255, 214, 0)  # yellow
INTERCEPT = (255, 0, 200)  # magenta
TEXT = (255, 255, 255)
BOX = (0, 0, 0)
GOOD, BAD = (40, 200, 80), (230, 40, 40)
OVERLAY_COLOURS = (TRUTH, PREDICTED, INTERCEPT, TEXT, BOX, GOOD, BAD)


def project(
    points: np.ndarray, view: np.ndarray, projection: np.ndarray, width: int, height: int
) -> tuple[np.ndarray, np.ndarray]:
    """Table-frame points (N, 3) to pixel coordinates (N, 2) and whether each is in front of the camera (N,).

    `view` and `projection` are 4 × 4 (row-major: clip = projection @ view @ [x, y, z, 1]); see the module
    docstring for the pixel convention.
    """
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    homo = np.hstack([pts, np.ones((len(pts), 1))])
    clip = homo @ (projection @ view).T
    w = clip[:, 3]
    front = w > 1e-9
    safe = np.where(front, w, 1.0)
    x, y = clip[:, 0] / safe, clip[:, 1] / safe
    uv = np.stack([(x + 1.0) * width / 2.0, (1.0 - y) * height / 2.0 - 1.0], axis=1)
    return uv, front


def _runs(uv: np.ndarray, keep: np.ndarray, limit: float) -> list[list[tuple[float, float]]]:
    """Consecutive kept points as polylines (a dropped point breaks the line); coordinates clamped to ±limit."""
    uv = np.clip(uv, -limit, limit)
    out, current = [], []
    for ok, (u, v) in zip(keep, uv, strict=True):
        if ok:
            current.append((float(u), float(v)))
        elif current:
            out.append(current)
            current = []
    if current:
        out.append(current)
    return [line for line in out if len(line) >= 2]


def dashes(line: Sequence[tuple[float, float]], on: float, off: float) -> list[list[tuple[float, float]]]:
    """A polyline cut into dashes `on` pixels long with `off`-pixel gaps."""
    pts = np.asarray(line, dtype=float)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0:
        return []
    out = []
    start = 0.0
    while start < s[-1]:
        stop = min(start + on, s[-1])
        inner = pts[(s > start) & (s < stop)]
        a = np.array([np.interp(start, s, pts[:, 0]), np.interp(start, s, pts[:, 1])])
        b = np.array([np.interp(stop, s, pts[:, 0]), np.interp(stop, s, pts[:, 1])])
        out.append([tuple(a), *map(tuple, inner), tuple(b)])
        start = stop + off
    return out


# -- overlays ---------------------------------------------------------------------------------------------------


def font(height: int) -> ImageFont.ImageFont:
    """Pillow's built-in font, sized to the image (about 1/28 of its height, at least 7 px)."""
    size = max(7, round(height / 28))
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # pragma: no cover - Pillow < 10.1 or no FreeType
        return ImageFont.load_default()


class Overlay:
    """Draws the paths, the intercept and the labels into frames of one camera.

    `table` is ((x0, x1), (y0, y1)): path points outside it are not drawn. The prediction runs to the planner's
    horizon (`timeline` = (horizon, dt)), far past the table's end: only its points up to time `until` are drawn.
    """

    def __init__(
        self,
        view: np.ndarray,
        projection: np.ndarray,
        width: int,
        height: int,
        z: float,
        truth_xy: np.ndarray,
        table: tuple[tuple[float, float], tuple[float, float]],
        title: str = "",
        until: float | None = None,
        timeline: tuple[float, float] | None = None,
    ):
        self.view, self.projection, self.width, self.height, self.z = view, projection, width, height, z
        self.table, self.title, self.until, self.timeline = table, title, until, timeline
        self.font = font(height)
        self.line = max(1, round(height / 180))
        self.small = height < 120  # too small for a legend and a title
        self.truth = self.polylines(truth_xy)
        self._predicted_src: np.ndarray | None = None
        self._predicted: list = []

    def pixels(self, xy: np.ndarray, z: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        zs = np.full((len(xy), 1), self.z if z is None else z)
        return project(np.hstack([xy, zs]), self.view, self.projection, self.width, self.height)

    def polylines(self, xy: np.ndarray) -> list:
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        if xy.size == 0:
            return []
        (x0, x1), (y0, y1) = self.table
        inside = (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1) & np.isfinite(xy).all(1)
        uv, front = self.pixels(np.where(np.isfinite(xy), xy, 0.0))
        return _runs(uv, inside & front, limit=8.0 * max(self.width, self.height))

    def predicted(self, xy: np.ndarray) -> list:
        if xy is not self._predicted_src:
            self._predicted_src, self._predicted = xy, self.polylines(xy[: self.keep(len(xy))])
        return self._predicted

    def keep(self, n: int) -> int:
        """How many of a prediction's n points lie before `until`. The planner predicts on the tail of its timeline
        {0, dt, …, horizon} (the times after the decision), so the i-th of n points is at (len(timeline) − n + i)·dt."""
        if self.timeline is None or self.until is None:
            return n
        horizon, dt = self.timeline
        total = len(np.arange(0.0, horizon + dt / 2, dt))
        if n > total:
            return n
        return max(0, min(n, int(np.floor(self.until / dt + 1e-9)) - (total - n) + 1))

    def draw(self, image: Image.Image, t: float, view: TrialView, outcome: tuple[str, bool] | None = None) -> None:
        """Draw into `image` (RGB): paths, intercept, time and phase; `outcome` (text, success) as a banner."""
        d = ImageDraw.Draw(image)
        for line in self.truth:
            d.line(line, fill=TRUTH, width=self.line)
        if view.predicted is not None and len(view.predicted):
            on = max(3.0, self.height / 50)
            for line in self.predicted(view.predicted):
                for dash in dashes(line, on, on * 0.6):
                    d.line(dash, fill=PREDICTED, width=self.line)
        if view.intercept is not None:
            self.marker(d, view.intercept)
        self.label(d, t, view.phase)
        if not self.small:
            self.legend(d)
        if outcome is not None:
            self.banner(d, *outcome)

    def marker(self, d: ImageDraw.ImageDraw, xy) -> None:
        uv, front = self.pixels(np.asarray(xy, dtype=float)[None, :2])
        if not front[0]:
            return
        u, v = uv[0]
        r = max(2.0, self.height / 55)
        d.ellipse((u - r, v - r, u + r, v + r), outline=INTERCEPT, width=self.line)
        d.line(((u - 1.6 * r, v), (u + 1.6 * r, v)), fill=INTERCEPT, width=self.line)
        d.line(((u, v - 1.6 * r), (u, v + 1.6 * r)), fill=INTERCEPT, width=self.line)

    def _box_text(self, d: ImageDraw.ImageDraw, xy: tuple[float, float], text: str, fill=TEXT, box=BOX) -> tuple:
        pad = max(1, self.font.size // 4) if hasattr(self.font, "size") else 2
        left, top, right, bottom = d.textbbox(xy, text, font=self.font)
        rect = (left - pad, top - pad, right + pad, bottom + pad)
        d.rectangle(rect, fill=box)
        d.text(xy, text, fill=fill, font=self.font)
        return rect

    def label(self, d: ImageDraw.ImageDraw, t: float, phase: str) -> None:
        text = f"t = {t:5.2f} s  {phase}" if not self.small else f"{t:.2f} {phase}"  # a new label every frame
        pad = 2 if self.small else 4
        self._box_text(d, (pad, pad), text)
        if self.title and not self.small:
            right = d.textbbox((0, 0), self.title, font=self.font)[2]
            self._box_text(d, (self.width - right - pad - 2, pad), self.title)

    def legend(self, d: ImageDraw.ImageDraw) -> None:
        entries = (
            ("true path", TRUTH, "line"),
            ("predicted at decision", PREDICTED, "dash"),
            ("intercept", INTERCEPT, "o"),
        )
        size = getattr(self.font, "size", 10)
        row, swatch, pad = size + 4, 2 * size, 4
        width = swatch + 6 + max(d.textbbox((0, 0), e[0], font=self.font)[2] for e in entries)
        top, left = self.height - len(entries) * row - 3 * pad, self.width - width - 3 * pad
        d.rectangle((left, top, self.width - pad, self.height - pad), fill=BOX)
        for i, (name, colour, kind) in enumerate(entries):
            y = top + pad + i * row + row / 2
            x0, x1 = left + pad, left + pad + swatch
            if kind == "line":
                d.line(((x0, y), (x1, y)), fill=colour, width=self.line + 1)
            elif kind == "dash":
                for a in np.arange(x0, x1, size * 0.8):
                    d.line(((a, y), (min(a + size * 0.5, x1), y)), fill=colour, width=self.line + 1)
            else:
                r = size * 0.35
                c = (x0 + x1) / 2
                d.ellipse((c - r, y - r, c + r, y + r), outline=colour, width=self.line)
                d.line(((c - 1.6 * r, y), (c + 1.6 * r, y)), fill=colour, width=self.line)
            d.text((x1 + 6, y), name, fill=TEXT, font=self.font, anchor="lm")

    def banner(self, d: ImageDraw.ImageDraw, text: str, success: bool) -> None:
        if self.small:
            text = "held" if success else "failed"
        left, top, right, bottom = d.textbbox((0, 0), text, font=self.font)
        x = (self.width - (right - left)) / 2
        y = self.height * 0.12 if not self.small else self.height - (bottom - top) - 4
        self._box_text(d, (x, y), text, fill=TEXT, box=GOOD if success else BAD)


def outcome_text(result: TrialResult) -> tuple[str, bool]:
    if result.success:
        return f"grasped: held at t = {result.grasp_time:.2f} s", True
    return f"failed: {result.failure_reason}", False


# -- sinks ------------------------------------------------------------------------------------------------------


def overlay_for(world, camera, truth_span: tuple[float, float], title: str = "") -> Overlay:
    """The Overlay of `camera`'s frames of `world`: the true path sampled over `truth_span` (s), the prediction
    drawn up to its end."""
    view, projection = camera.matrices(world.client)
    pose, scene, planner = camera.pose, world.spec.scene, world.spec.planner
    ts = np.arange(truth_span[0], truth_span[1] + PATH_DT / 2, PATH_DT)
    truth = np.asarray(world.path.position(ts), dtype=float)
    table = (tuple(scene.table_x), tuple(scene.table_y))
    return Overlay(
        view,
        projection,
        pose.width,
        pose.height,
        scene.belt_height,
        truth,
        table,
        title,
        until=truth_span[1],
        timeline=(planner.horizon, planner.dt),
    )
