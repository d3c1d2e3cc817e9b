"""Perception: the camera finds the cube within millimetres across the belt, and says so when it cannot."""

import math

import numpy as np
import pytest

from dgrasp.spec import ExperimentSpec, load_spec, with_overrides
from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim

from dgrasp.sim.camera import PRESETS, Camera  # noqa: E402
from dgrasp.sim.world import World  # noqa: E402


def sightings(preset, ys, arm_q=None):
    spec = ExperimentSpec()
    errors, missed = [], []
    with World(spec, visual=True) as world:
        world.carrier.update = lambda t: None
        world.arm.reset(arm_q if arm_q is not None else world.model.ready)
        camera = Camera(world.client, PRESETS[preset])
        for y in ys:
            quat = world.client.getQuaternionFromEuler([0, 0, 0.4 * y])
            world.client.resetBasePositionAndOrientation(world.object, [0.6, y, 0.065], quat)
            world.client.stepSimulation()
            truth = np.array(world.client.getBasePositionAndOrientation(world.object)[0])
            seen = camera.locate(camera.capture(rgb=False), world.object, 0.05, (world.table, world.carrier.body))
            if seen.position is None:
                missed.append((y, seen.reason))
            else:
                errors.append(np.linalg.norm(seen.position[:2] - truth[:2]))
    return np.array(errors), missed


@pytest.mark.parametrize("preset", ["side", "head"])
def test_position_error_across_the_belt(preset):
    # the arm standing upright, clear of the belt, so the cube is visible everywhere from both presets
    errors, missed = sightings(preset, np.linspace(-0.4, 0.4, 9), arm_q=[0.0, 0.0, 0.0, -0.1, 0.0, 1.6, 0.8])
    assert not missed
    assert errors.mean() <= 0.003 and errors.max() <= 0.006, errors


def test_an_occluded_or_absent_cube_gives_no_observation():
    spec = ExperimentSpec()
    with World(spec, visual=True) as world:
        world.carrier.update = lambda t: None
        world.arm.reset(world.model.ready)
        camera = Camera(world.client, PRESETS["side"])
        world.client.resetBasePositionAndOrientation(world.object, [0.6, 2.5, 0.065], [0, 0, 0, 1])
        assert camera.locate(camera.capture(), world.object, 0.05).position is None  # out of view
        # a box standing between the camera and the cube hides part of it
        import pybullet as pb

        world.client.resetBasePositionAndOrientation(world.object, [0.6, 0.0, 0.065], [0, 0, 0, 1])
        wall = world.client.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.01, 0.02, 0.1])
        world.client.createMultiBody(0, wall, -1, [0.8, 0.0, 0.1])
        seen = camera.locate(camera.capture(), world.object, 0.05, (world.table, world.carrier.body))
        assert seen.position is None and seen.reason == "occluded"


def test_camera_trial_counts_frames_and_errors():
    from dgrasp.trial.run import run_trial

    spec = with_overrides(load_spec(EXPERIMENTS / "smoke.yaml"), ["observer.type=camera", "observer.noise_std=0"])
    result = run_trial(spec, 0)
    assert result.success, result.detail
    assert result.frames > 10 and result.obs_error_mean < 0.003
    # every miss has a cause, and the side camera sees the whole belt: the only misses are the arm hiding the cube
    # once it has moved over it; while the robot only watches, no frame is missed
    assert result.frames_missed == result.frames_occluded + result.frames_out_of_view
    assert result.frames_out_of_view == 0 and result.frames_missed_watching == 0
    assert result.frames_missed < result.frames / 2


def test_a_window_is_the_full_frame_there_and_culling_keeps_it():
    from dgrasp.sim.perception import PerceptionScene

    with World(ExperimentSpec()) as world:
        world.arm.reset(world.model.ready)
        world.step(60)
        scene = PerceptionScene(world)
        scene.sync(world)
        camera = Camera(scene.client, PRESETS["side"])
        full = camera.capture(rgb=False)
        window = camera.window_around(world.object_state().position, 0.08)
        part = camera.capture(rgb=False, window=window)
        rows, cols = slice(window.v0, window.v0 + window.height), slice(window.u0, window.u0 + window.width)
        assert np.array_equal(part.segmentation, full.segmentation[rows, cols])
        assert np.abs(part.depth - full.depth[rows, cols]).max() < 1e-6
        scene.cull(camera, window)
        culled = camera.capture(rgb=False, window=window)
        assert np.array_equal(culled.segmentation, part.segmentation) and np.array_equal(culled.depth, part.depth)
        surfaces = (world.table, world.carrier.body)
        a, b = camera.locate(full, world.object, 0.05, surfaces), camera.locate(part, world.object, 0.05, surfaces)
        assert np.abs(a.position - b.position).max() < 1e-6
        scene.close()


def test_the_perception_copy_hides_the_cube_wherever_the_arm_really_does():
    # the Panda drawn from its collision hulls: wherever the full meshes hide the cube or touch its outline (an
    # occlusion), the hulls do too; they are a little larger, and only edge pixels of the cube may differ
    from dgrasp.sim.ik import IKSolver
    from dgrasp.sim.perception import PerceptionScene
    from dgrasp.sim.robots import PANDA

    ik = IKSolver(PANDA)
    with World(ExperimentSpec(), visual=True) as world:
        world.carrier.update = lambda t: None
        scene = PerceptionScene(world)
        real, copy = Camera(world.client, PRESETS["side"]), Camera(scene.client, PRESETS["side"])
        surfaces = (world.table, world.carrier.body)
        verdicts = []
        for y in (-0.1, 0.0, 0.1):
            world.client.resetBasePositionAndOrientation(world.object, [0.6, y, 0.065], [0, 0, 0, 1])
            for dy, z in ((0.0, 0.2), (0.0, 0.11), (0.04, 0.11), (-0.04, 0.15), (0.06, 0.09), (0.0, 0.07)):
                world.arm.reset(ik.solve((0.6, y + dy, z), np.pi / 2, np.asarray(PANDA.ready)).q)
                scene.sync(world)
                frames = real.capture(rgb=False), copy.capture(rgb=False)
                seen_real, seen_copy = (f.segmentation == world.object for f in frames)
                assert np.sum(seen_copy & ~seen_real) <= 2, (y, dy, z)
                a, b = (
                    cam.locate(f, world.object, 0.05, surfaces) for cam, f in zip((real, copy), frames, strict=True)
                )
                verdicts.append((a.reason, b.reason))
                if a.reason:  # not seen for real: not seen by the copy either
                    assert b.position is None, (y, dy, z, a.reason)
        assert {"occluded"} <= {a for a, _ in verdicts} and {""} <= {a for a, _ in verdicts}
        scene.close()
    ik.close()


def test_a_camera_trial_watched_for_pictures_is_the_same_trial():
    # pictures load the full meshes into the world; perception renders its own copy, so nothing it sees changes
    from dgrasp.render.animation import row_differences
    from dgrasp.trial.run import run_trial

    spec = with_overrides(load_spec(EXPERIMENTS / "smoke.yaml"), ["observer.type=camera", "observer.noise_std=0"])
    plain, watched = run_trial(spec, 1), run_trial(spec, 1, watch=lambda world, view: None)
    assert plain.frames > 10 and row_differences(plain.row(), watched.row()) == []


@pytest.mark.parametrize(
    ("sets", "before_mm", "look_alike"),
    [
        (["object.shape=mesh", "object.urdf=duck_vhacd.urdf"], 16.2, 0),
        (["object.shape=random_urdf", "object.index=559", "object.scale=0.6"], 27.1, 0),
        (["object.shape=random_urdf", "object.index=782", "object.scale=0.6"], 7.1, 1),
    ],
)
def test_objects_whose_top_is_off_their_centre_are_located_from_their_views(sets, before_mm, look_alike):
    """The camera's top-face centre is off the body's origin by `before_mm` on average for these (the duck's head
    is its top); the views of the object's own model (dgrasp/sim/views.py) take that offset off. Their yaw (mod π)
    comes from the long axis of the visible points against the nearest view's; from the top face's axis against
    the footprint's it was 22°, 78° and 10° off on average (the duck's a third of the time not seen at all). The
    oracle is the simulator's pose, at 10 points of the belt and 3 yaws each. random_urdf 782 looks alike from
    yaws whose offsets differ: `look_alike` placements (782's, y = 0.2 m at 73° from its start pose) take the other
    view's offset, 12.8 mm off (found when a new grasp turned its start pose; 72 views instead of 36 do not help)."""
    from dgrasp.trial.observers import make_observer

    spec = load_spec(EXPERIMENTS / "linear.yaml", [*sets, "observer.type=camera", "observer.noise_std=0"])
    rng, errors, yaw_errors = np.random.default_rng(1), [], []
    with World(spec, visual=True) as world:
        world.carrier.update = lambda t: None
        world.arm.reset(world.model.ready)
        observer = make_observer(spec, np.random.default_rng(0), world)
        c = world.client
        pos, quat = c.getBasePositionAndOrientation(world.object)
        for y in np.linspace(-0.4, 0.5, 10):
            for yaw in rng.uniform(0, 2 * np.pi, 3):
                turned = c.multiplyTransforms([0, 0, 0], c.getQuaternionFromEuler([0, 0, yaw]), [0, 0, 0], quat)[1]
                c.resetBasePositionAndOrientation(world.object, [0.6, y, pos[2]], turned)
                observer.located, observer.seen = [], None  # each placement is a new sighting
                seen = observer.observe(world)
                truth = c.getBasePositionAndOrientation(world.object)[0]
                errors.append(np.hypot(seen.x - truth[0], seen.y - truth[1]))
                yaw_errors.append(abs(math.degrees(math.remainder(seen.yaw - world.object_state().yaw, math.pi))))
    assert np.mean(errors) < 0.003 < before_mm / 1000 and np.sum(np.asarray(errors) >= 0.006) == look_alike
    assert np.max(errors) < 0.015
    seen_yaws = np.array(yaw_errors)[np.isfinite(yaw_errors)]
    assert len(seen_yaws) >= 28 and np.mean(seen_yaws) < 4.0 and np.median(seen_yaws) < 2.5


def test_a_signature_turned_back_is_itself_and_its_spread_turns_as_a_tensor():
    from dgrasp.sim.views import turned

    signature = np.array([0.01, -0.004, 3e-4, 1e-4, 2e-4])
    np.testing.assert_allclose(turned(turned(signature, 0.7), -0.7), signature, atol=1e-15)
    quarter = turned(signature, np.pi / 2)  # x → y, y → −x: the offset turns, xx and yy swap, xy changes sign
    np.testing.assert_allclose(quarter, [0.004, 0.01, 2e-4, -1e-4, 3e-4], atol=1e-15)
