"""`dgrasp render`: one trial as an animation, and `scene.png`, the picture of the setup.

The trial is re-run deterministically (`run_trial` with the evaluation's seed) with a recorder that renders a frame
(TinyRenderer, a camera preset of dgrasp/sim/camera.py) every 1/fps sim seconds, from the start of the carrier's
ramp to the end of the trial; the last frame, which names the outcome, is held for HOLD_S. Overlays are drawn into
each frame with Pillow: the true path (world.path at the belt-top height), the path predicted at the decision, the
chosen intercept point, and the sim time and phase. Rendering only reads the world, so the trial's result row is
the one `dgrasp evaluate` writes (wall-clock columns aside); `render_trial` runs the trial once without rendering
too and reports whether the two rows agree.

Pixel coordinates (u, v) are Pillow's drawing coordinates: u = (x_ndc + 1)·W/2, v = (1 − y_ndc)·H/2 − 1, the inverse
of dgrasp.sim.camera.Camera.lift (measured against TinyRenderer's segmentation masks: within a pixel).
"""

from __future__ import annotations

import importlib.util
import io
import math
import os
import tempfile
import time
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from dgrasp.results import atomic_write_bytes
from dgrasp.spec import ExperimentSpec
from dgrasp.trial import WALL_CLOCK_COLUMNS, TrialResult, TrialView, run_trial

HOLD_S = 1.0  # the last frame (with the outcome) is shown this long (s)
PATH_DT = 0.02  # true path sample spacing (s)
PATH_AHEAD_S = 2.0  # the true and the predicted path are drawn up to the trial's end plus this (s)
MP4_NEEDS_EXTRA = 'an .mp4 needs the optional extra: pip install -e ".[video]"'
FORMATS = (".gif", ".mp4")

# Overlay colours (RGB): chosen to stand out on the tan table, the dark belt, the grey arm and the red cube.
TRUTH = (0, 215, 255)  # cyan
PREDICTED = (255, 214, 0)  # yellow
INTERCEPT = (255, 0, 200)  # magenta
TEXT = (255, 255, 255)
BOX = (0, 0, 0)
GOOD, BAD = (40, 200, 80), (230, 40, 40)
OVERLAY_COLOURS = (TRUTH, PREDICTED, INTERCEPT, TEXT, BOX, GOOD, BAD)


@dataclass(frozen=True)
class RenderInfo:
    """What `render_trial` wrote and what the trial did."""

    path: Path
    frames: int  # rendered frames (the GIF holds exactly these; an MP4 repeats the last for HOLD_S)
    width: int
    height: int
    fps: float
    camera: str
    render_s_per_frame: float  # wall time per frame: TinyRenderer + overlays + encoding into the palette (s)
    bytes: int  # file size
    sim_start: float  # sim time of the first frame (s; negative during the ramp)
    sim_end: float  # the trial's end (s)
    row: dict  # the trial's trials.csv row
    success: bool
    failure_reason: str
    unchanged: bool  # the row equals the unrendered run's (wall-clock columns aside)


# -- checks -----------------------------------------------------------------------------------------------------


def check_output(path: str | Path) -> None:
    """Raise ValueError (a one-line message) when `path` cannot be written as an animation: not .gif/.mp4, or .mp4
    without the optional extra `video` (imageio + imageio-ffmpeg)."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise ValueError("the animation must be a .gif or .mp4 file")
    if suffix == ".mp4" and not have_ffmpeg():
        raise ValueError(MP4_NEEDS_EXTRA)


def have_ffmpeg() -> bool:
    """Whether imageio and imageio-ffmpeg (the optional extra `video`) are importable."""
    return all(importlib.util.find_spec(name) is not None for name in ("imageio", "imageio_ffmpeg"))


# -- projection -------------------------------------------------------------------------------------------------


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


def _dashes(line: Sequence[tuple[float, float]], on: float, off: float) -> list[list[tuple[float, float]]]:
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
                for dash in _dashes(line, on, on * 0.6):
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


class _GifSink:
    """Frames quantised to one palette (the first frame's colours plus the overlay colours exactly), no dithering:
    still parts of the scene keep their indices from frame to frame, so Pillow stores only the changed boxes."""

    def __init__(self, fps: float):
        self.fps = fps
        self.frames: list[Image.Image] = []
        self.palette: Image.Image | None = None

    def add(self, image: Image.Image) -> None:
        if self.palette is None:
            self.palette = _palette(image)
        self.frames.append(image.quantize(palette=self.palette, dither=Image.Dither.NONE))

    def finish(self, path: Path) -> None:
        frame_ms = round(1000.0 / self.fps)
        durations = [frame_ms] * len(self.frames)
        durations[-1] += round(1000.0 * HOLD_S)
        buf = io.BytesIO()
        first, *rest = self.frames
        first.save(buf, format="GIF", save_all=True, append_images=rest, duration=durations, loop=0, optimize=True)
        atomic_write_bytes(path, buf.getvalue())


def _palette(image: Image.Image) -> Image.Image:
    n = len(OVERLAY_COLOURS)
    base = image.quantize(colors=256 - n, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    colours = (base.getpalette() or [])[: 3 * (256 - n)]
    colours += [0] * (3 * (256 - n) - len(colours))
    colours += [c for rgb in OVERLAY_COLOURS for c in rgb]
    palette = Image.new("P", (1, 1))
    palette.putpalette(colours)
    return palette


class _Mp4Sink:
    """Frames streamed to ffmpeg (imageio-ffmpeg, H.264, yuv420p); odd sizes are padded by a pixel."""

    def __init__(self, path: Path, fps: float):
        import imageio.v2 as imageio

        self.path, self.fps = path, fps
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".mp4", dir=path.parent)
        os.close(fd)
        self.tmp = Path(tmp)
        self.writer = imageio.get_writer(
            self.tmp, format="FFMPEG", fps=fps, codec="libx264", pixelformat="yuv420p", macro_block_size=1
        )
        self.last: np.ndarray | None = None

    def add(self, image: Image.Image) -> None:
        frame = np.asarray(image.convert("RGB"))
        h, w = frame.shape[:2]
        frame = np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")
        self.writer.append_data(frame)
        self.last = frame

    def finish(self, path: Path) -> None:
        for _ in range(round(HOLD_S * self.fps)):
            self.writer.append_data(self.last)
        self.writer.close()
        os.replace(self.tmp, path)

    def abort(self) -> None:
        try:
            self.writer.close()
        finally:
            self.tmp.unlink(missing_ok=True)


# -- recording --------------------------------------------------------------------------------------------------


class FrameRecorder:
    """A `run_trial` recorder: renders a frame every 1/fps sim seconds (on the sim clock, frames at whole multiples
    of 1/fps) with overlays, and hands each one, a frame late, to `sink` — the last one is drawn again with the
    outcome by `finish`."""

    def __init__(
        self,
        camera,
        fps: float,
        sink,
        truth_span: tuple[float, float],
        title: str = "",
        progress: Callable[[int, int], None] | None = None,
        total: int = 0,
    ):
        self.camera, self.fps, self.sink, self.truth_span, self.title = camera, fps, sink, truth_span, title
        self.progress, self.total = progress, total
        self.overlay: Overlay | None = None
        self.next_k: int | None = None
        self.frames = 0
        self.wall = 0.0
        self.first_t = math.nan
        self.pending: tuple[np.ndarray, float, TrialView] | None = None

    def __call__(self, world, view: TrialView) -> None:
        t = world.t
        if self.next_k is None:
            self.next_k = math.ceil(t * self.fps - 1e-6)
        if t < self.next_k / self.fps - 1e-9:
            return
        start = time.perf_counter()
        if self.overlay is None:
            self.overlay = overlay_for(world, self.camera, self.truth_span, self.title)
            self.first_t = t
        rgb = self.camera.capture(world.client)
        self._emit()
        self.pending = (rgb, t, view)
        self.frames += 1
        self.next_k = math.floor(t * self.fps + 1e-6) + 1
        self.wall += time.perf_counter() - start
        if self.progress is not None:
            self.progress(self.frames, max(self.total, self.frames))

    def _emit(self, outcome: tuple[str, bool] | None = None) -> None:
        if self.pending is None:
            return
        start = time.perf_counter()
        rgb, t, view = self.pending
        image = Image.fromarray(rgb)
        self.overlay.draw(image, t, view, outcome)
        self.sink.add(image)
        self.pending = None
        self.wall += time.perf_counter() - start

    def finish(self, result: TrialResult, path: Path) -> None:
        if self.pending is None:
            raise RuntimeError("the trial ended before the first frame was rendered")
        self._emit(outcome_text(result))
        start = time.perf_counter()
        self.sink.finish(path)
        self.wall += time.perf_counter() - start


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


def expected_frames(t_start: float, t_end: float, fps: float, dt: float) -> int:
    """Frames a FrameRecorder renders when called after every step from t_start + dt to t_end."""
    first = math.ceil((t_start + dt) * fps - 1e-6)
    last = math.floor(t_end * fps + 1e-6)
    return max(0, last - first + 1)


def row_differences(a: dict, b: dict, ignore: Sequence[str] = WALL_CLOCK_COLUMNS) -> list[str]:
    """The columns in which two trial rows differ (NaN equals NaN), `ignore` aside."""
    differ = []
    for key in sorted(set(a) | set(b)):
        if key in ignore:
            continue
        x, y = a.get(key), b.get(key)
        if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
            continue
        if x != y:
            differ.append(key)
    return differ


def render_trial(
    spec: ExperimentSpec,
    trial: int,
    path: str | Path,
    fps: float = 20.0,
    width: int = 480,
    height: int = 360,
    camera: str = "oblique",
    progress: bool = True,
) -> RenderInfo:
    """Re-run trial `trial` of `spec` and write it as an animated GIF (or MP4) to `path`.

    Raises ValueError for a bad `path` (see `check_output`) or camera preset. The trial runs twice: once plain (its
    row is the reference, and its length sizes the progress bar), once rendered.
    """
    from dgrasp.runner import rich_progress
    from dgrasp.sim.render_frames import FrameCamera, camera_pose

    path = Path(path)
    check_output(path)
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    cam = FrameCamera(camera_pose(camera, width, height))
    plain = run_trial(spec, trial)
    dt = 1.0 / spec.sim.rate_hz
    t_start = _start_time(spec)
    total = expected_frames(t_start, plain.sim_s, fps, dt)
    kind = "" if spec.name == spec.path.type else f", {spec.path.type}"
    title = f"{spec.name}{kind}, {spec.path.speed:g} m/s, trial {trial}"
    sink = _Mp4Sink(path, fps) if path.suffix.lower() == ".mp4" else _GifSink(fps)
    try:
        bar_context = rich_progress(f"render {spec.name} trial {trial}", total) if progress else nullcontext()
        with bar_context as bar:
            recorder = FrameRecorder(cam, fps, sink, (t_start, plain.sim_s + PATH_AHEAD_S), title, bar, total)
            result = run_trial(spec, trial, watch=recorder)
            recorder.finish(result, path)
    except BaseException:
        if isinstance(sink, _Mp4Sink):
            sink.abort()
        raise
    row = result.row()
    return RenderInfo(
        path=path,
        frames=recorder.frames,
        width=width,
        height=height,
        fps=fps,
        camera=camera,
        render_s_per_frame=recorder.wall / max(recorder.frames, 1),
        bytes=path.stat().st_size,
        sim_start=recorder.first_t,
        sim_end=result.sim_s,
        row=row,
        success=result.success,
        failure_reason=result.failure_reason,
        unchanged=not row_differences(row, plain.row()),
    )


def _start_time(spec: ExperimentSpec) -> float:
    """The trial's first sim time: the start of the carrier's ramp (−ramp; the start jitter shifts the path, not
    the clock)."""
    from dgrasp import paths

    return float(paths.from_spec(spec.path).profile.start_time)


# -- scene.png --------------------------------------------------------------------------------------------------

SCENE_PHASES = ("descending", "waiting", "moving", "observing")  # the scene shows the first of these reached
CAMERA_GLYPH = (255, 120, 0)  # orange
CARRIERS = {"linear": "conveyor belt", "circular": "turntable", "sinusoidal": "carrier plate"}


@dataclass
class _Shot:
    t: float
    view: TrialView
    overview: np.ndarray
    perception: np.ndarray
    overlays: tuple[Overlay, Overlay]
    points: dict


class _SceneRecorder:
    """Captures both cameras at the first step of each phase in SCENE_PHASES."""

    def __init__(self, overview, perception, truth_span: tuple[float, float]):
        self.cameras = (overview, perception)
        self.truth_span = truth_span
        self.shots: dict[str, _Shot] = {}

    def __call__(self, world, view: TrialView) -> None:
        if view.phase not in SCENE_PHASES or view.phase in self.shots:
            return
        overlays = tuple(overlay_for(world, c, self.truth_span) for c in self.cameras)
        rgb = tuple(c.capture(world.client) for c in self.cameras)
        self.shots[view.phase] = _Shot(world.t, view, *rgb, overlays, _landmarks(world))

    def best(self) -> _Shot:
        for phase in SCENE_PHASES:
            if phase in self.shots:
                return self.shots[phase]
        raise RuntimeError("the trial ended before the object was observed")


def _landmarks(world) -> dict:
    """Table-frame anchor points of the scene's labels (m)."""
    spec = world.spec
    h = spec.scene.belt_height
    bx, by, _ = world.model.base_xyz
    cube = world.object_state().position
    if spec.path.type == "linear":
        carrier = (spec.path.x + spec.scene.belt_width / 2, spec.scene.table_y[0] / 2, h)
    elif spec.path.type == "circular":
        cx, cy = spec.path.center
        carrier = (cx, cy - spec.path.radius - 0.04, h)
    else:
        x, y = np.asarray(world.path.position(world.t), dtype=float)
        carrier = (x + 0.07, y - 0.07, h)
    return {
        f"{spec.robot.title()} arm": (bx, by, 0.35),
        CARRIERS.get(spec.path.type, "carrier"): carrier,
        f"cube ({spec.object.size * 100:g} cm)": tuple(cube),
    }


def _callout(overlay: Overlay, d: ImageDraw.ImageDraw, point, text: str, offset: tuple[float, float]) -> None:
    """A label in a box, `offset` pixels from the projection of `point`, with a leader line to it."""
    uv, front = project(
        np.asarray(point, dtype=float)[None], overlay.view, overlay.projection, overlay.width, overlay.height
    )
    if not front[0]:
        return
    u, v = uv[0]
    left, top, right, bottom = d.textbbox((0, 0), text, font=overlay.font)
    x = min(max(4.0, u + offset[0] - (right - left) / 2), overlay.width - (right - left) - 6)
    y = min(max(4.0, v + offset[1] - (bottom - top) / 2), overlay.height - (bottom - top) - 6)
    d.line(((u, v), (x + (right - left) / 2, y + (bottom - top) / 2)), fill=BOX, width=1)
    d.ellipse((u - 2, v - 2, u + 2, v + 2), fill=TEXT, outline=BOX)
    overlay._box_text(d, (x, y), text)


def _camera_glyph(overlay: Overlay, d: ImageDraw.ImageDraw, pose, seen: Overlay, length: float = 0.2) -> None:
    """A camera (its pose, and `seen`, the overlay of its frames, for its matrices) as a frustum `length` m deep
    with a dashed line of sight to its target, projected into `overlay`'s frames."""
    inverse = np.linalg.inv(seen.projection @ seen.view)
    eye = np.asarray(pose.eye, dtype=float)
    corners = []
    for x, y in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        far = inverse @ np.array([x, y, 1.0, 1.0])
        ray = far[:3] / far[3] - eye
        corners.append(eye + length * ray / np.linalg.norm(ray))
    pts = np.vstack([eye, *corners, pose.target])
    uv, front = project(pts, overlay.view, overlay.projection, overlay.width, overlay.height)
    if not front.all():
        return
    e, c, target = uv[0], uv[1:5], uv[5]
    for dash in _dashes([tuple(e), tuple(target)], 6, 4):
        d.line(dash, fill=CAMERA_GLYPH, width=1)
    for corner in c:
        d.line((tuple(e), tuple(corner)), fill=CAMERA_GLYPH, width=2)
    d.polygon([tuple(p) for p in c], outline=CAMERA_GLYPH, width=2)


def scene_image(spec: ExperimentSpec, trial: int = 0, width: int = 640, height: int = 480) -> Image.Image:
    """The setup as a two-panel picture: (a) an overview of robot, carrier, cube and the side (perception) camera,
    with the true and predicted paths and the intercept; (b) the side camera's view at the same moment (the first
    step of the descent to the intercept, else of waiting, moving or observing)."""
    from dgrasp.sim.render_frames import FrameCamera, camera_pose

    overview = FrameCamera(camera_pose("overview", width, height))
    perception = FrameCamera(camera_pose("side", width, height))
    plain = run_trial(spec, trial)
    recorder = _SceneRecorder(overview, perception, (_start_time(spec), plain.sim_s + PATH_AHEAD_S))
    run_trial(spec, trial, watch=recorder)
    shot = recorder.best()
    panels = []
    for rgb, overlay in zip((shot.overview, shot.perception), shot.overlays, strict=True):
        image = Image.fromarray(rgb)
        overlay.title = ""
        overlay.draw(image, shot.t, shot.view)
        panels.append(image)
    a, b = panels
    d = ImageDraw.Draw(a)
    ov = shot.overlays[0]
    _camera_glyph(ov, d, perception.pose, shot.overlays[1])
    offsets = ((-0.16 * width, -0.1 * height), (-0.12 * width, 0.1 * height), (0.1 * width, -0.12 * height))
    for (text, point), offset in zip(shot.points.items(), offsets, strict=True):
        _callout(ov, d, point, text, offset)
    _callout(ov, d, perception.pose.eye, "side camera (perception)", (0.0, -0.1 * height))
    header = round(height / 14)
    gap = max(4, width // 80)
    sheet = Image.new("RGB", (2 * width + gap, height + header), (255, 255, 255))
    sheet.paste(a, (0, header))
    sheet.paste(b, (width + gap, header))
    d = ImageDraw.Draw(sheet)
    f = font(round(height * 1.15))
    carrier = CARRIERS.get(spec.path.type, "carrier")
    titles = (
        f"(a) {spec.name}: {spec.robot.title()} arm, {carrier} at {spec.path.speed:g} m/s, trial {trial}",
        "(b) the side camera's view (observer.type: camera)",
    )
    for i, title in enumerate(titles):
        d.text((i * (width + gap) + 6, header / 2), title, fill=(0, 0, 0), font=f, anchor="lm")
    return sheet


def write_scene(spec: ExperimentSpec, path: str | Path, trial: int = 0, width: int = 640, height: int = 480) -> Path:
    """Write `scene_image` as a PNG (no metadata: the same bytes on every run). Returns `path`."""
    buf = io.BytesIO()
    scene_image(spec, trial, width, height).save(buf, format="PNG", optimize=True)
    atomic_write_bytes(path, buf.getvalue())
    return Path(path)


def summary_text(info: RenderInfo) -> str:
    """One paragraph for stdout."""
    row = info.row
    outcome = f"success, grasp time {row['grasp_time']:.2f} s" if info.success else f"failed: {info.failure_reason}"
    size = f"{info.bytes / 1e6:.2f} MB" if info.bytes >= 1e5 else f"{info.bytes / 1e3:.0f} kB"
    text = (
        f"trial {row['trial']} (seed {row['seed']}, {row['path']} {row['speed']:g} m/s): {outcome}. "
        f"Rendered {info.frames} frames {info.width}x{info.height} at {info.fps:g} fps from the {info.camera} camera "
        f"(sim t = {info.sim_start:.2f} to {info.sim_end:.2f} s, {info.render_s_per_frame * 1000:.0f} ms wall per "
        f"frame); wrote {info.path} ({size})."
    )
    if not info.unchanged:
        text += " Note: the rendered run's row differs from the unrendered run's (planner.compute_time: measured?)."
    return text
