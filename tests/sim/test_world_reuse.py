"""World reuse is invisible: a World restarted after a trial (built at another start offset) behaves bit for bit as
a new World, for every path type and both robots; and trial rows are the same both ways (apart from wall-clock
columns), ground truth and camera."""

import math

import numpy as np
import pytest

from dgrasp.spec import ExperimentSpec, load_spec, with_overrides
from dgrasp.trial import env
from dgrasp.trial.run import WALL_CLOCK_COLUMNS, run_trial
from tests.conftest import EXPERIMENTS
from tests.sim.worlds import trajectory

pytestmark = pytest.mark.sim

PATHS = {
    "linear": ["path.type=linear", "path.speed=0.3"],
    "circular": ["path.type=circular", "path.speed=0.3"],
    "sinusoidal": ["path.type=sinusoidal", "path.speed=0.3"],
    "sinusoidal, modulated": ["path.type=sinusoidal", "path.profile.type=modulated", "path.profile.amplitude=0.5"],
}


@pytest.mark.parametrize("robot", ["panda", "fetch"])
@pytest.mark.parametrize("path", list(PATHS))
def test_a_restarted_world_steps_as_a_new_one(path, robot):
    from dgrasp.sim.world import World

    spec = with_overrides(ExperimentSpec(), [f"robot={robot}", *PATHS[path]])
    with World(spec, start_offset=0.013) as used, World(spec, start_offset=-0.011) as new:
        used.arm.reset(used.model.ready, opening=0.02)
        used.arm.follow(used.arm.plan([used.model.ready, new.arm.q() + 0.2]), used.t)
        # a trial's worth: the arm moved, the object still rides its carrier (on the sinusoid's plate it keeps its
        # place, so its contacts would survive restoreState and warm-start the next trial: caught here)
        trajectory(used, 900)
        used.restart(spec, start_offset=-0.011)
        assert used.t == new.t
        np.testing.assert_array_equal(trajectory(used, 300), trajectory(new, 300))


SETTINGS = {
    "linear-panda": ("linear.yaml", ["path.speed=0.3"]),
    "circular-panda": ("circular.yaml", ["path.speed=0.2"]),
    "sinusoidal-panda": ("sinusoidal.yaml", ["path.speed=0.2"]),
    "linear-fetch": ("paper.yaml", ["robot=fetch", "path.speed=0.2"]),  # the object rides off the table
    "camera-linear-panda": ("linear.yaml", ["path.speed=0.3", "observer.type=camera", "observer.noise_std=0"]),
    "track-linear-panda": ("linear.yaml", ["path.speed=0.5", "controller.type=track"]),  # the velocity layer too
    # A resting object placed per trial, and an arm on a driving base (its constraint's pivot restarts too).
    "static-panda": ("static.yaml", []),
    "mobile-track-panda": ("mobile.yaml", ["controller.type=track"]),
    # Profiles and poses drawn per trial: the reused world takes trial 1's draws, not those it was built with.
    "random-profile-panda": ("random_speed.yaml", ["predictor.detector=cusum"]),
    "posed-step-track-panda": (
        "profiles.yaml",
        [
            "controller.type=track",
            "path.pose.distance=[0.35,0.45]",
            "path.pose.angle=[-30,30]",
            "path.start_distance=0.5",
            "planner.tpose_grid=line",
        ],
    ),
}


def comparable(result) -> dict:
    return {
        k: ("nan" if isinstance(v, float) and math.isnan(v) else v)
        for k, v in result.row().items()
        if k not in WALL_CLOCK_COLUMNS
    }


@pytest.mark.parametrize("name", list(SETTINGS))
def test_a_trial_on_a_reused_world_gives_the_row_of_a_new_one(name):
    file, sets = SETTINGS[name]
    spec = load_spec(EXPERIMENTS / file, sets)
    fresh = comparable(run_trial(spec, 1, reuse_world=False))
    env.close_idle_worlds()
    built = env.STATS.built
    run_trial(spec, 2)  # builds the world at trial 2's start offset and runs a whole trial in it
    restarted = env.STATS.restarted
    reused = comparable(run_trial(spec, 1))
    assert env.STATS.built == built + 1 and env.STATS.restarted == restarted + 1, "the world was not reused"
    assert reused == fresh
    env.close_idle_worlds()


def test_idle_worlds_are_bounded_and_closed():
    env.close_idle_worlds()
    for speed in (0.2, 0.25, 0.3, 0.35, 0.4):  # five settings, five world keys
        run_trial(load_spec(EXPERIMENTS / "smoke.yaml", [f"path.speed={speed}"]), 0)
    assert sum(len(w) for w in env._idle.values()) == env.MAX_IDLE_WORLDS
    env.close_idle_worlds()
    assert not env._idle
