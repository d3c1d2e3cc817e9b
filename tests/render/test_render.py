"""dgrasp render: frames on the sim clock, a trial unchanged by rendering, identical reruns, overlays in the right
pixels, and a clear error for an .mp4 without the optional extra."""

import io
import math
import re

import numpy as np
import pytest
from PIL import Image, ImageSequence

from dgrasp import render
from dgrasp.spec import load_spec
from dgrasp.trial.run import run_trial
from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim

W, H, FPS = 64, 48, 5.0


@pytest.fixture(scope="module")
def spec():
    return load_spec(EXPERIMENTS / "smoke.yaml", ())


@pytest.fixture(scope="module")
def rendered(spec, tmp_path_factory):
    out = tmp_path_factory.mktemp("render")
    runs = [
        render.render_trial(spec, 0, out / f"run{i}.gif", fps=FPS, width=W, height=H, progress=False) for i in (0, 1)
    ]
    return runs


def gif_frames(path):
    with Image.open(path) as im:
        return [(f.convert("RGB"), f.info.get("duration")) for f in ImageSequence.Iterator(im)], im.size


def test_frames_follow_the_sim_clock(spec, rendered):
    info = rendered[0]
    start = -spec.path.ramp  # the carrier's ramp starts the run
    assert info.sim_start >= start and info.sim_start == pytest.approx(math.ceil(start * FPS) / FPS, abs=1e-6)
    assert abs(info.frames - (info.sim_end - start) * FPS) <= 1
    frames, size = gif_frames(info.path)
    assert size == (W, H) and len(frames) == info.frames
    assert all(f.size == (W, H) for f, _ in frames)
    durations = [d for _, d in frames]
    assert durations[:-1] == [round(1000 / FPS)] * (len(frames) - 1)
    assert durations[-1] == round(1000 / FPS) + round(1000 * render.HOLD_S)  # the outcome is held
    assert info.bytes == info.path.stat().st_size and info.width == W and info.height == H


def test_rendering_does_not_change_the_trial(spec, rendered):
    plain = run_trial(spec, 0).row()
    for info in rendered:
        assert render.row_differences(info.row, plain) == []
        assert info.unchanged and info.success == plain["success"] and info.failure_reason == plain["failure_reason"]
    assert rendered[0].row["success"], "the smoke trial grasps the cube"


def test_a_rerun_gives_identical_frames(rendered):
    a, b = (info.path.read_bytes() for info in rendered)
    assert a == b


def test_overlays_appear_once_decided(rendered):
    frames, _ = gif_frames(rendered[0].path)

    def has(image, colour):
        return bool(np.all(np.asarray(image) == colour, axis=-1).any())

    first, last = frames[0][0], frames[-1][0]
    assert has(first, render.TRUTH) and not has(first, render.INTERCEPT) and not has(first, render.PREDICTED)
    assert has(last, render.INTERCEPT) and has(last, render.PREDICTED)


def test_summary_names_the_file_and_the_frames(rendered):
    info = rendered[0]
    text = render.summary_text(info)
    assert str(info.path) in text and f"{info.frames} frames {W}x{H}" in text and "success" in text


def test_an_mp4_without_the_video_extra_is_a_clear_error(spec, tmp_path, monkeypatch):
    monkeypatch.setattr(render.sinks, "have_ffmpeg", lambda: False)  # as on a machine without the extra
    out = tmp_path / "trial.mp4"
    with pytest.raises(ValueError, match=re.escape('an .mp4 needs the optional extra: pip install -e ".[video]"')):
        render.check_output(out)
    with pytest.raises(ValueError, match="optional extra"):
        render.render_trial(spec, 0, out, fps=FPS, width=W, height=H, progress=False)
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_only_gif_and_mp4_are_animations():
    render.check_output("a/b.GIF")
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        render.check_output("trial.png")


def test_projection_of_a_simple_camera():
    import pybullet as pb

    # looking straight down from 1 m with a 90° field of view: the image spans ±1 m at the table, x to the right,
    # y up; pixel (u, v) = ((x_ndc + 1)·W/2, (1 − y_ndc)·H/2 − 1)
    view = np.asarray(pb.computeViewMatrix([0, 0, 1], [0, 0, 0], [0, 1, 0])).reshape(4, 4, order="F")
    projection = np.asarray(pb.computeProjectionMatrixFOV(90, 1.0, 0.1, 10)).reshape(4, 4, order="F")
    points = np.array([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0], [-1, -1, 0], [0, 0, 0.5], [0, 0, 2]])
    uv, front = render.project(points, view, projection, 100, 100)
    expected = [[50, 49], [75, 49], [50, 24], [0, 99], [50, 49]]
    np.testing.assert_allclose(uv[:5], expected, atol=1e-4)
    assert front.tolist() == [True] * 5 + [False]  # a point above the camera is behind it


def test_projection_lands_on_the_rendered_cube():
    from dgrasp.sim.camera import Camera
    from dgrasp.sim.render_frames import FrameCamera, camera_pose
    from dgrasp.sim.world import World
    from dgrasp.spec import ExperimentSpec

    with World(ExperimentSpec()) as world:
        centre = [0.62, 0.03, world.surface_z + 0.025]
        world.client.resetBasePositionAndOrientation(world.object, centre, [0, 0, 0, 1])
        for preset in ("oblique", "top", "side"):
            pose = camera_pose(preset, 160, 120)
            view, projection = FrameCamera(pose).matrices(world.client)
            seg = Camera(world.client, pose).capture(rgb=False).segmentation
            v, u = np.nonzero(seg == world.object)
            uv, front = render.project(np.array([centre]), view, projection, 160, 120)
            assert front[0]
            assert abs(uv[0, 0] - u.mean()) <= 0.6 and abs(uv[0, 1] - v.mean()) <= 0.6, (preset, uv, u.mean(), v.mean())


def test_scene_png_is_two_labelled_panels_and_deterministic(spec):
    a, b = io.BytesIO(), io.BytesIO()
    render.scene_image(spec, 0, 160, 120).save(a, format="PNG")
    render.scene_image(spec, 0, 160, 120).save(b, format="PNG")
    assert a.getvalue() == b.getvalue()
    image = Image.open(a)
    assert image.width > 2 * 160 and image.height > 120
    assert b"tIME" not in a.getvalue()  # no timestamp chunk


def test_an_mp4_with_the_video_extra(spec, tmp_path):
    pytest.importorskip("imageio_ffmpeg", reason='the optional extra: pip install -e ".[video]"')
    import imageio.v2 as imageio

    info = render.render_trial(spec, 0, tmp_path / "trial.mp4", fps=FPS, width=W, height=H, progress=False)
    with imageio.get_reader(info.path) as reader:
        frames = [frame for frame in reader]
    assert len(frames) == info.frames + round(render.HOLD_S * FPS)  # the last frame is held
    assert frames[0].shape == (H, W, 3) and info.unchanged
    assert [p.name for p in tmp_path.iterdir()] == ["trial.mp4"]  # no temporary file left behind
