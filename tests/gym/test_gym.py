"""The Gymnasium environment: gymnasium's own checker, seeds that reproduce episodes and `dgrasp evaluate`'s trials,
a baseline that grasps through the action, truncation, bad input, and no physics client left open."""

import gc
import warnings

import gymnasium
import numpy as np
import pybullet
import pytest

import dgrasp.gym
from dgrasp.gym.policies import TrackPolicy, run_episodes
from dgrasp.trial.recorder import WALL_CLOCK_COLUMNS
from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim
SMOKE = EXPERIMENTS / "smoke.yaml"
LINEAR = EXPERIMENTS / "linear.yaml"


def make(**kwargs):
    return gymnasium.make(dgrasp.gym.ENV_ID, **{"spec": SMOKE, **kwargs})


def test_gymnasiums_env_checker_passes_without_warnings():
    from gymnasium.utils.env_checker import check_env

    env = make(render_mode="rgb_array", render_size=(64, 48))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    env.close()
    assert [str(w.message) for w in caught] == []


def test_a_scripted_episode_is_the_evaluations_trial():
    """reset(seed=i) with the matching controller is trial i of `dgrasp evaluate`: the same row."""
    from dgrasp.trial.run import run_trial

    env = make(spec=LINEAR, controller="track", overrides={"path.speed": 0.3})
    (info,) = run_episodes(env, TrackPolicy(env.unwrapped.experiment), [1])
    expected = run_trial(env.unwrapped.experiment, 1).row()
    env.close()
    assert info["result"] == pytest.approx(
        {k: v for k, v in expected.items() if k not in WALL_CLOCK_COLUMNS}, nan_ok=True
    )


def _episode(env, seed, steps=12):
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    for _ in range(steps):
        obs, *_ = env.step(np.array([0.2, -0.1, 0.0, 0.1, -1.0], dtype=np.float32))
        trace.append(obs)
    return trace


def test_the_same_seed_gives_the_same_episode_and_unseeded_resets_follow_it():
    env = make()
    first, again, other = _episode(env, 3), _episode(env, 3), _episode(env, 4)
    assert all(np.array_equal(a[k], b[k]) for a, b in zip(first, again, strict=True) for k in a)
    assert not np.array_equal(first[-1]["object_y"], other[-1]["object_y"])
    trials = []
    for _ in range(2):
        env.reset(seed=3)
        trials.append([env.reset()[1]["trial"], env.reset()[1]["trial"]])
    env.close()
    assert trials[0] == trials[1] and len({3, *trials[0]}) == 3


def test_the_tracking_policy_grasps_through_the_action_on_observations_alone():
    env = gymnasium.make(dgrasp.gym.ENV_ID, spec=LINEAR, overrides={"path.speed": 0.3})
    obs, _ = env.reset(seed=0)
    policy, total, done = TrackPolicy(env.unwrapped.experiment), 0.0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total, done = total + reward, terminated or truncated
    env.close()
    assert terminated and not truncated and total == 1.0
    assert info["success"] and info["failure_reason"] == "" and info["result"]["grasp_time"] > 0


def test_the_sim_time_budget_truncates():
    env = make(overrides={"sim.max_sim_s": 0.3}, control_hz=10)
    env.reset(seed=0)
    done, steps = False, 0
    while not done:
        _, _, terminated, truncated, info = env.step(np.zeros(5, dtype=np.float32))
        done, steps = terminated or truncated, steps + 1
    env.close()
    assert (
        truncated and not terminated and info["failure_reason"] == "timeout" and steps == 3
    )  # the budget is passed at the end of the third tick (t = 0.3 s)


@pytest.mark.parametrize(
    ("kwargs", "action", "message"),
    [
        ({"overrides": {"path.sped": 0.3}}, None, "path.sped"),
        ({"control_hz": 0}, None, "control_hz"),
        ({"controller": "teleport"}, None, "controller"),
        ({"controller": 1}, None, "controller: expected None or a controller's name, got 1"),
        ({}, np.zeros(4), "shape"),
        ({}, np.array([0.0, 0.0, np.nan, 0.0, 0.0]), "action[2] (vz)"),
    ],
)
def test_bad_input_is_a_value_error_naming_the_key(kwargs, action, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")):
        env = make(**kwargs).unwrapped  # unwrapped: the error itself, not the passive checker's
        env.reset(seed=0)
        try:
            env.step(action)
        finally:
            env.close()


def test_no_physics_client_is_left_open_by_close_or_by_garbage_collection():
    env = make()
    env.reset(seed=0)
    client = env.unwrapped.env.world.client._client
    env.close()
    assert not pybullet.isConnected(physicsClientId=client)
    env = make()
    env.reset(seed=0)
    client = env.unwrapped.env.world.client._client
    del env
    gc.collect()
    assert not pybullet.isConnected(physicsClientId=client)


def test_two_environments_run_in_an_async_vector_env():
    single = make()
    expected, _ = single.reset(seed=1)
    single.close()
    vec = gymnasium.vector.AsyncVectorEnv([make, make])
    try:
        obs, _ = vec.reset(seed=[0, 1])
        assert np.array_equal(obs["joint_pos"][1], expected["joint_pos"])
        for _ in range(3):
            obs, _, terminated, _, _ = vec.step(np.zeros((2, 5), dtype=np.float32))
        assert obs["grasp_pose"].shape == (2, 4) and not terminated.any()
    finally:
        vec.close()


def test_the_observation_carries_each_observed_yaw_wrapped_and_flags_the_unseen():
    from dgrasp.controllers.interface import Observation
    from dgrasp.gym.agent import ObservationBuffer, observe

    buffer = ObservationBuffer(4)
    buffer.recent.extend([Observation(0.0, 0.6, 0.1, 0.0, 3.5), Observation(0.1, 0.6, 0.2, 0.1)])  # a NaN yaw last
    proprio = {"q": np.zeros(7), "qd": np.zeros(7), "opening": 0.04}
    obs = observe(buffer, 0.2, proprio, ((0.6, 0.0, 0.3), (1.0, 0.0, 0.0, 0.0)))
    np.testing.assert_allclose(obs["object_yaw"], [0.0, 3.5 - 2 * np.pi, 0.0, 0.0], atol=1e-6)  # newest first
    np.testing.assert_array_equal(obs["object_yaw_valid"], [0.0, 1.0, 0.0, 0.0])
    np.testing.assert_array_equal(obs["object_valid"], [1.0, 1.0, 0.0, 0.0])


@pytest.mark.parametrize(
    "overrides",
    [["path.speed=0.3"], "path.speed=0.3", ("path.speed", 0.3), [("path.speed", 0.3)], 0.3, b"x", "", []],
)
def test_overrides_that_are_not_a_mapping_are_refused_naming_overrides(overrides):
    with pytest.raises(ValueError, match=r"^overrides: expected a mapping of dotted spec keys to values"):
        make(overrides=overrides)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({1: 0.3}, "overrides: key 1 is not a dotted spec key"),
        ({"path.speed=0.3": 1}, "overrides: key 'path.speed=0.3' is not a dotted spec key"),
        ({"path.speed": float("nan")}, "overrides: path.speed: nan is not a finite number"),
        ({"path.speed": object()}, "overrides: path.speed: <object object"),
        ({"path.speed": "fast"}, "smoke.yaml (with overrides): path.speed:"),
    ],
)
def test_a_bad_key_or_value_in_overrides_is_named(overrides, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        make(overrides=overrides)


def test_any_mapping_is_taken_as_overrides_numpy_values_too():
    from types import MappingProxyType

    env = make(overrides=MappingProxyType({"path.speed": np.float64(0.25), "sim.max_sim_s": np.int64(9)}))
    assert env.unwrapped.experiment.path.speed == 0.25 and env.unwrapped.experiment.sim.max_sim_s == 9
    env.close()


@pytest.mark.parametrize(
    "size", [(0, 0), (0, 48), (-5, 10), (64, -1), (15, 64), (64, 4097), (10**9, 10), (64.0, 48), (True, 48),
             (64,), (64, 48, 3), "64x48", None, np.array([64, 48])],
)  # fmt: skip
def test_a_bad_render_size_is_refused_naming_it_with_the_clis_bounds(size):
    """A zero side divided by zero and a negative one aborted the interpreter: refused at construction, with or
    without a render mode, before any world exists."""
    from dgrasp.errors import FRAME_SIDE_PX, InputError

    assert FRAME_SIDE_PX == (16, 4096)  # the CLI's --size bounds, one definition
    for mode in ("rgb_array", None):
        with pytest.raises(InputError, match=r"^render_size: expected \(width, height\) in pixels, each an integer "):
            make(render_mode=mode, render_size=size)


def test_the_smallest_render_size_renders():
    env = make(render_mode="rgb_array", render_size=[16, 16])
    env.reset(seed=0)
    frame = env.render()
    env.close()
    assert frame.shape == (16, 16, 3) and frame.dtype == np.uint8


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"shaping": "1"}, r"shaping: expected a number from 0 to 100, got '1'"),
        ({"shaping": 1e308}, "shaping: expected a number from 0 to 100"),
        ({"shaping": 100.5}, "shaping: expected a number from 0 to 100"),
        ({"shaping": -0.1}, "shaping: "),
        ({"shaping": float("inf")}, "shaping: "),
        ({"shaping": True}, "shaping: "),
        ({"render_mode": "human"}, r"render_mode: expected None or one of \['rgb_array'\], got 'human'"),
        ({"render_mode": "rgb_array_list"}, "render_mode: "),
        ({"render_mode": ["rgb_array"]}, "render_mode: "),
        ({"camera": "bogus"}, "camera: expected a preset of dgrasp render, one of side, "),
        ({"camera": None}, "camera: "),
        ({"camera": 3}, "camera: "),
        ({"camera": ["side"]}, "camera: "),
        ({"control_hz": True}, r"control_hz: expected a number \(Hz\), got True"),
        ({"control_hz": "30"}, "control_hz: "),
        ({"n_observations": True}, "n_observations: expected an integer from 1 to 1000, got True"),
        ({"n_observations": 8.0}, "n_observations: "),
        ({"n_observations": "8"}, "n_observations: "),
        ({"n_observations": 0}, "n_observations: "),
        ({"overrides": {"path": {"speed": 0.3}}}, r"overrides: path: a value is a scalar or a list, not a mapping"),
        ({"overrides": {"path..speed": 0.3}}, "overrides: key 'path..speed' is not a dotted spec key"),
        ({"overrides": {".speed": 0.3}}, "overrides: key '.speed' is not a dotted spec key"),
        ({"spec": None, "overrides": {"seed": "!!int 0b11"}}, "overrides: seed: "),
    ],
)
def test_every_argument_is_checked_at_construction_naming_it(kwargs, message):
    """Through gymnasium.make, before any world exists: no TypeError, no argument taken as another (True as 1), no
    mode gymnasium would wrap (HumanRendering failed at the first reset), no camera refused only at render()."""
    with pytest.raises(ValueError, match="^" + message) as err:
        gymnasium.make(dgrasp.gym.ENV_ID, **{"spec": SMOKE, **kwargs})
    assert "--set" not in str(err.value)


def test_numpy_arguments_are_taken():
    env = make(shaping=np.float64(2.0), n_observations=np.int64(4), control_hz=np.float32(30.0), camera="top")
    env.reset(seed=0)
    _, reward, *_ = env.step(np.zeros(5, dtype=np.float32))
    assert -1e3 < reward < 0 and env.unwrapped.n == 4
    env.close()
