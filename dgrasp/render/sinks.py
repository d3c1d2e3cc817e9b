"""Where rendered frames go: an animated GIF (Pillow) or an MP4 (the optional `video` extra)."""

from __future__ import annotations

import importlib.util
import io
import os
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from dgrasp.files import atomic_write_bytes
from dgrasp.render.overlay import OVERLAY_COLOURS

MP4_NEEDS_EXTRA = 'an .mp4 needs the optional extra: pip install -e ".[video]"'
FORMATS = (".gif", ".mp4")
HOLD_S = 1.0  # the last frame (with the outcome) is shown this long (s)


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


class GifSink:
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


class Mp4Sink:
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
