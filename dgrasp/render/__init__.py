"""`dgrasp render`: one trial as an animation (animation.py), and `scene.png`, the picture of the setup (scene.py).

The trial is re-run deterministically (`run_trial` with the evaluation's seed) with a watcher that renders a frame
(TinyRenderer, a camera preset of dgrasp/sim/camera.py) every 1/fps sim seconds; overlays (overlay.py) show the true
path, the path predicted at the decision, the chosen intercept, the sim time and the phase; frames go to a GIF or
an MP4 (sinks.py). Rendering only reads the world, so the trial's row is the one `dgrasp evaluate` writes.

May import: trial, controllers, sim, tpose, report, planning, motion, spec, and dgrasp's shared modules.
"""

from dgrasp.render.animation import (
    NothingToRender,
    RenderInfo,
    expected_frames,
    render_trial,
    row_differences,
    summary_text,
)
from dgrasp.render.overlay import INTERCEPT, PREDICTED, TRUTH, Overlay, project
from dgrasp.render.scene import scene_image, write_scene
from dgrasp.render.sinks import FORMATS, HOLD_S, check_output, have_ffmpeg

__all__ = [
    "FORMATS",
    "HOLD_S",
    "INTERCEPT",
    "PREDICTED",
    "TRUTH",
    "NothingToRender",
    "Overlay",
    "RenderInfo",
    "check_output",
    "expected_frames",
    "have_ffmpeg",
    "project",
    "render_trial",
    "row_differences",
    "scene_image",
    "summary_text",
    "write_scene",
]
