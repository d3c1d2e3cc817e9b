"""`scene.png`: the picture of the setup: robot, carrier, cube and the perception camera, and what it sees."""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from dgrasp.files import atomic_write_bytes
from dgrasp.render.animation import start_time
from dgrasp.render.overlay import BOX, PATH_AHEAD_S, TEXT, Overlay, dashes, font, overlay_for, project
from dgrasp.spec import ExperimentSpec
from dgrasp.trial.run import TrialView, run_trial

SCENE_PHASES = ("descending", "waiting", "moving", "observing")  # the scene shows the first of these reached
CAMERA_GLYPH = (255, 120, 0)  # orange
CARRIERS = {"linear": "conveyor belt", "circular": "turntable", "sinusoidal": "carrier plate", "static": "pad"}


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
        (f"cube ({spec.object.size * 100:g} cm)" if spec.object.shape == "cube" else spec.object.shape): tuple(cube),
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
    for dash in dashes([tuple(e), tuple(target)], 6, 4):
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
    recorder = _SceneRecorder(overview, perception, (start_time(spec), plain.sim_s + PATH_AHEAD_S))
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
