"""`DynamicGraspEnv`: one dgrasp trial as a Gymnasium episode (see docs/gym.md).

An episode is a `dgrasp.trial.run.TrialRun` over a `dgrasp.trial.env.Env`, driven one control tick (1/control_hz
of sim time) at a time: the same world, observer, compute charging and recorder as `dgrasp evaluate`, so the episode's
`info["result"]` is a trials.csv row. Seeds: `reset(seed=s)` runs trial s of the spec (its generator is
SeedSequence([spec.seed, s]), as in `dgrasp evaluate`); `reset()` draws a trial from np_random. With
`controller=None` the actions drive the arm; with `controller="track"` (or "intercept") that scripted controller
drives it and the actions are ignored: its episodes are the evaluation's trials, bit for bit.
"""

from __future__ import annotations

import math
import numbers
import time
from collections.abc import Mapping
from pathlib import Path
from typing import ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces

from dgrasp.controllers import controller_class, make_controller
from dgrasp.controllers.base import Lifted
from dgrasp.errors import checked_frame_size
from dgrasp.failures import Failure
from dgrasp.gym.agent import ActionController, ObservationBuffer, checked_action, observation_keys, observe
from dgrasp.gym.judge import GraspJudge
from dgrasp.spec import ExperimentSpec, SpecError, load_spec, with_overrides
from dgrasp.trial.env import Env
from dgrasp.trial.recorder import WALL_CLOCK_COLUMNS
from dgrasp.trial.run import TrialRun

EPS = 1e-9
BOUNDS = {  # finite bounds of each observation key (the values stay well inside them)
    "object_x": (-5.0, 5.0),
    "object_y": (-5.0, 5.0),
    "object_age": (0.0, 1e4),
    "object_valid": (0.0, 1.0),
    "object_yaw": (-4.0, 4.0),
    "object_yaw_valid": (0.0, 1.0),
    "joint_pos": (-10.0, 10.0),
    "joint_vel": (-100.0, 100.0),
    "grasp_pose": (-5.0, 5.0),
    "gripper_width": (0.0, 1.0),
    "time_since_first": (0.0, 1e4),
}


def resolve_spec(spec, overrides) -> ExperimentSpec:
    """A spec file (str or Path), an ExperimentSpec, or None (the schema's defaults), with `overrides` (None or a
    mapping of dotted keys to values) applied and validated; ValueError naming `overrides` (or a SpecError naming
    the key) otherwise."""
    assignments = override_assignments(overrides)
    if not isinstance(spec, ExperimentSpec | str | Path | None):
        raise ValueError(f"spec: expected a spec file path or an ExperimentSpec, got {type(spec).__name__}")
    try:
        if isinstance(spec, ExperimentSpec):
            return with_overrides(spec, assignments, "overrides") if assignments else spec
        if spec is None:
            return with_overrides(ExperimentSpec(), assignments, "overrides")
        return load_spec(spec, assignments)
    except SpecError as exc:  # the spec package names its assignments --set; here they came from `overrides`
        source = (
            "overrides" if exc.source.startswith("--set ") else exc.source.replace("(with --set)", "(with overrides)")
        )
        raise SpecError(source, exc.key, exc.message) from None


def override_assignments(overrides) -> list[str]:
    """`overrides` (None, or a mapping of dotted spec keys to values) as --set's "key=value" assignments; a
    ValueError naming `overrides` for anything else (a list, a string, a key that is not a dotted name, a value
    that is not plain data)."""
    if overrides is None:
        return []
    if not isinstance(overrides, Mapping):
        raise ValueError(
            f"overrides: expected a mapping of dotted spec keys to values, e.g. {{'path.speed': 0.3}}, "
            f"got {type(overrides).__name__} {_short(overrides)}"
        )
    assignments = []
    for key, value in overrides.items():
        if not isinstance(key, str) or "=" in key or any(not part.strip() for part in key.split(".")):
            raise ValueError(f"overrides: key {_short(key)} is not a dotted spec key such as 'path.speed'")
        if isinstance(value, Mapping):
            raise ValueError(
                f"overrides: {key}: a value is a scalar or a list, not a mapping (write {{'{key}.<key>': value}})"
            )
        assignments.append(f"{key.strip()}={_yaml_value(key, value)}")
    return assignments


def _yaml_value(key: str, value) -> str:
    import json

    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"overrides: {key}: {value!r} is not a finite number")
    try:  # JSON is YAML: the value is parsed and validated like --set's; numpy scalars and arrays become plain
        plain = value.tolist() if isinstance(value, np.ndarray | np.generic) else value
        return json.dumps(list(plain) if isinstance(plain, tuple) else plain, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"overrides: {key}: {_short(value)} is not a plain value ({exc})") from None


def _short(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"


RENDER_MODES = ["rgb_array"]
MAX_SHAPING = 100.0  # at 100, a second 10 cm from the object costs 100 times the success reward (+1)


def _integer(value) -> bool:
    """Whether `value` is an int (numpy's too), not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_)


def _real(value) -> bool:
    """Whether `value` is a finite real number (numpy's too), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_) and math.isfinite(value)


class DynamicGraspEnv(gymnasium.Env):
    """Grasp an object moving on its carrier; see docs/gym.md for the spaces, the reward and the seeds."""

    metadata: ClassVar[dict] = {"render_modes": RENDER_MODES, "render_fps": 30}

    def __init__(
        self,
        spec=None,
        overrides=None,
        control_hz: float = 30.0,
        controller: str | None = None,
        n_observations: int = 8,
        shaping: float = 0.0,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (320, 240),
        camera: str = "oblique",
    ):
        self.experiment = resolve_spec(spec, overrides)
        if controller is not None:
            if not isinstance(controller, str):
                raise ValueError(f"controller: expected None or a controller's name, got {controller!r}")
            controller_class(controller)  # ValueError naming the choices for a name nothing gives
            if controller != self.experiment.controller.type:
                self.experiment = with_overrides(self.experiment, [f"controller.type={controller}"], "controller")
        self.control_hz = _checked_rate(control_hz, self.experiment.sim.rate_hz)
        if not _integer(n_observations) or not 1 <= n_observations <= 1000:
            raise ValueError(f"n_observations: expected an integer from 1 to 1000, got {_short(n_observations)}")
        if not (_real(shaping) and 0 <= shaping <= MAX_SHAPING):
            raise ValueError(f"shaping: expected a number from 0 to {MAX_SHAPING:g}, got {_short(shaping)}")
        if render_mode is not None and (not isinstance(render_mode, str) or render_mode not in RENDER_MODES):
            raise ValueError(f"render_mode: expected None or one of {RENDER_MODES}, got {_short(render_mode)}")
        self.scripted, self.n, self.shaping = controller, int(n_observations), float(shaping)
        self.render_mode, self.metadata = render_mode, {**self.metadata, "render_fps": self.control_hz}
        render_size = checked_frame_size(render_size, "render_size")  # as the CLI's --size: 16 to 4096 px a side
        camera_pose = _checked_camera(camera, render_size)  # with or without a render mode, as render_size
        self._camera = _frame_camera(camera_pose) if render_mode else None
        self.env = Env(self.experiment, visual=True if render_mode else None)
        n_joints = len(self.env.res.q_pregrasp)
        self.observation_space = spaces.Dict(
            {
                key: spaces.Box(*BOUNDS[key], shape=(size,), dtype=np.float32)
                for key, size in observation_keys(self.n, n_joints).items()
            }
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(5,), dtype=np.float32)
        self.run: TrialRun | None = None
        self.trial = -1

    # -- the Gymnasium API ------------------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        # seed s: trial s; no seed: a trial drawn from np_random (deterministic after a seeded reset, and
        # different in each environment of a vector env, which gymnasium seeds s, s + 1, ...)
        self.trial = int(seed) if seed is not None else int(self.np_random.integers(2**31))
        self._wall0 = time.perf_counter()
        controller = make_controller(self.experiment) if self.scripted else ActionController(self.experiment)
        self.run = TrialRun(self.env, self.trial, controller)
        self.buffer = ObservationBuffer(self.n)
        self.judge = GraspJudge(self.env, self.experiment)
        self.ticks = 0
        while not self.run.done and self.env.t < -EPS:  # the carrier's ramp: nothing to decide yet
            self._advance()
        self.t0 = self.env.t
        return self._observation(), self._info()

    def step(self, action):
        if self.run is None:
            raise RuntimeError("step() before reset()")
        a = checked_action(action)
        if self.run.done:
            raise RuntimeError("step() after the episode ended: call reset()")
        if not self.scripted:
            self.run.controller.set_action(a)
        self.ticks += 1
        t_tick = self.t0 + self.ticks / self.control_hz
        while not self.run.done and self.env.t < t_tick - EPS:
            self._advance()
        reward = self._reward()
        done = self.run.done
        truncated = done and self.run.recorder.failure == Failure.TIMEOUT.value
        return self._observation(), reward, done and not truncated, truncated, self._info()

    def render(self):
        if self._camera is None or self.env.world is None:
            return None
        return self._camera.capture(self.env.world.client)

    def close(self) -> None:
        """Close the episode's world (its physics client); the environment can be reset again."""
        self.env.close(keep=False)
        self.run = None
        super().close()

    # -- internals --------------------------------------------------------------------------------------------

    def _advance(self) -> None:
        run = self.run
        run.advance()
        self.buffer.extend(run.last_step)

    def _reward(self) -> float:
        """+1 when the object is held at lift height (the episode then ends), plus the optional shaping."""
        run = self.run
        reward = 0.0
        if not run.done and not self.scripted:
            verdict = self.judge.after_tick(run.controller.closed)
            if verdict is not None:
                failure, detail = verdict
                if failure is None:
                    run.controller.report(Lifted(self.env.t))
                run.controller.finish(failure, detail)
                run.conclude()
        if run.done and run.recorder.success:
            reward += 1.0
        if self.shaping and self.env.world is not None:
            reward -= self.shaping * self.judge.shaping_cost() / self.control_hz
        return float(reward)

    def _observation(self) -> dict:
        env = self.env
        return observe(self.buffer, env.t, env.proprioception(), env.grasp_frame())

    def _info(self) -> dict:
        """The trial index and sim time; at the end, the failure reason ('' on success) and the trial's row."""
        info = {"trial": self.trial, "t": float(self.env.t)}
        if self.run is not None and self.run.done:
            row = self.run.result(time.perf_counter() - self._wall0).row()
            info["success"] = bool(row["success"])
            info["failure_reason"] = row["failure_reason"]
            info["result"] = {k: v for k, v in row.items() if k not in WALL_CLOCK_COLUMNS}
            info["wall_s"] = row["wall_s"]
        return info


def make_env(**kwargs) -> DynamicGraspEnv:
    """gymnasium.make's entry point: a function, not the class, so that gymnasium passes `render_mode` through as
    given (with the class's metadata in view, it turns "human" into "rgb_array" under a HumanRendering wrapper that
    fails at the first reset without pygame); a mode not in metadata["render_modes"] is refused at construction."""
    return DynamicGraspEnv(**kwargs)


def _checked_rate(control_hz, rate_hz: float) -> float:
    if not _real(control_hz):
        raise ValueError(f"control_hz: expected a number (Hz), got {_short(control_hz)}")
    hz = float(control_hz)
    if not 0 < hz <= rate_hz:
        raise ValueError(f"control_hz: expected 0 < control_hz ≤ sim.rate_hz ({rate_hz:g}), got {control_hz!r}")
    return hz


def _checked_camera(camera, size):
    """The pose of `camera` (a preset name of `dgrasp render`) at `size` pixels; ValueError naming camera."""
    from dgrasp.sim.camera import PRESETS
    from dgrasp.sim.render_frames import camera_pose

    try:
        if not isinstance(camera, str):
            raise ValueError(camera)
        return camera_pose(camera, *size)
    except ValueError:  # camera_pose also takes "overview", scene.png's camera
        raise ValueError(
            f"camera: expected a preset of dgrasp render, one of {', '.join(PRESETS)}, got {_short(camera)}"
        ) from None


def _frame_camera(pose):
    from dgrasp.sim.render_frames import FrameCamera

    return FrameCamera(pose)
