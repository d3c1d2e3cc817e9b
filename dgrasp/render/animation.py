"""`dgrasp render`: one trial as an animation.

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

import math
import time
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from dgrasp.render.overlay import PATH_AHEAD_S, Overlay, outcome_text, overlay_for
from dgrasp.render.sinks import GifSink, Mp4Sink, check_output
from dgrasp.spec import ExperimentSpec
from dgrasp.trial.run import WALL_CLOCK_COLUMNS, TrialResult, TrialView, run_trial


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


class NothingToRender(ValueError):
    """The trial ends before its first frame (it failed at its set-up, e.g. an `ungraspable` object): `result` is
    its row, which says why. Raised before anything is written."""

    def __init__(self, result: TrialResult):
        self.result = result
        why = f"{result.failure_reason} ({result.detail})" if result.detail else result.failure_reason
        super().__init__(
            f"trial {result.trial} ends at its start as {why or 'a success'}, before its first frame: nothing to render"
        )


# -- checks -----------------------------------------------------------------------------------------------------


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
            raise NothingToRender(result)
        self._emit(outcome_text(result))
        start = time.perf_counter()
        self.sink.finish(path)
        self.wall += time.perf_counter() - start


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

    Raises ValueError for a bad `path` (see `check_output`) or camera preset, and NothingToRender, before writing
    anything, for a trial that ends before its first frame. The trial runs twice: once plain (its row is the
    reference, and its length sizes the progress bar), once rendered.
    """
    from dgrasp.jobs import rich_progress
    from dgrasp.sim.render_frames import FrameCamera, camera_pose

    path = Path(path)
    check_output(path)
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    cam = FrameCamera(camera_pose(camera, width, height))
    plain = run_trial(spec, trial)
    dt = 1.0 / spec.sim.rate_hz
    t_start = start_time(spec)
    total = expected_frames(t_start, plain.sim_s, fps, dt)
    if total == 0:
        raise NothingToRender(plain)
    kind = "" if spec.name == spec.path.type else f", {spec.path.type}"
    title = f"{spec.name}{kind}, {spec.path.speed:g} m/s, trial {trial}"
    sink = Mp4Sink(path, fps) if path.suffix.lower() == ".mp4" else GifSink(fps)
    try:
        bar_context = rich_progress(f"render {spec.name} trial {trial}", total) if progress else nullcontext()
        with bar_context as bar:
            recorder = FrameRecorder(cam, fps, sink, (t_start, plain.sim_s + PATH_AHEAD_S), title, bar, total)
            result = run_trial(spec, trial, watch=recorder)
            recorder.finish(result, path)
    except BaseException:
        if isinstance(sink, Mp4Sink):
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


def start_time(spec: ExperimentSpec) -> float:
    """The trial's first sim time: the start of the carrier's ramp (−ramp; the start jitter shifts the path, not
    the clock)."""
    from dgrasp.motion import paths
    from dgrasp.spec.path_section import ROBOT_BASE_XY

    return float(paths.from_spec(spec.path, base=ROBOT_BASE_XY[spec.robot]).profile.start_time)


# -- scene.png --------------------------------------------------------------------------------------------------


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
