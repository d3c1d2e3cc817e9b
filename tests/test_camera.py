"""Perception: the camera finds the cube within millimetres across the belt, and says so when it cannot."""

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
    from dgrasp.trial import run_trial

    spec = with_overrides(load_spec(EXPERIMENTS / "smoke.yaml"), ["observer.type=camera", "observer.noise_std=0"])
    result = run_trial(spec, 0)
    assert result.success, result.detail
    assert result.frames > 10 and result.obs_error_mean < 0.003
    # every miss has a cause, and the side camera sees the whole belt: the only misses are the arm hiding the cube
    # once it has moved over it; while the robot only watches, no frame is missed
    assert result.frames_missed == result.frames_occluded + result.frames_out_of_view
    assert result.frames_out_of_view == 0 and result.frames_missed_watching == 0
    assert result.frames_missed < result.frames / 2
