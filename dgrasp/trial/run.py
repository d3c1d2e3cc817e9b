"""One trial, end to end: an environment, a controller from the registry, and the recorder.

Timeline (trial time t, s): the carrier ramps up before t = 0; the observer samples from t = 0; the controller
decides after every physics step from what the robot may know; the world keeps moving while the robot computes
(every charge delays what follows it). Grasp time is the sim time from the first observation to the object held at
lift height. A failure is a result with a reason, never an exception.
"""

from __future__ import annotations

import time

import numpy as np

from dgrasp.controllers import make_controller
from dgrasp.controllers.base import Controller, Phase, TrialView
from dgrasp.errors import first_line
from dgrasp.failures import Failure
from dgrasp.planning.otg import RUCKIG_ERRORS
from dgrasp.spec import ExperimentSpec
from dgrasp.trial.env import Env, trial_rng
from dgrasp.trial.recorder import WALL_CLOCK_COLUMNS, Recorder, Stop, TrialResult

# a library's numerical failure inside a controller: the trial's planner_error, never a bug
LIBRARY_ERRORS = (*RUCKIG_ERRORS, np.linalg.LinAlgError)

__all__ = ["WALL_CLOCK_COLUMNS", "TrialResult", "TrialView", "run_trial", "trial_rng"]


def run_trial(
    spec: ExperimentSpec,
    trial: int,
    watch=None,
    example: bool = False,
    controller: Controller | None = None,
    reuse_world: bool = True,
) -> TrialResult:
    """Run trial `trial` of `spec` from scratch.

    `watch`, if given, is called as watch(world, view) after every physics step with a TrialView (phase, decision);
    it is for rendering and must not change the world. With `example`, the result carries the trial's geometry for
    the top-down plot (rows of kind truth, observation, prediction, candidate, chosen, object, gripper).
    `controller` overrides the one `controller.type` names. `reuse_world` False builds a new World for the trial
    instead of restarting one this process keeps (the result is the same bit for bit; it costs the build).
    """
    wall0 = time.perf_counter()
    with Env(spec, visual=True if watch is not None else None, reuse=reuse_world) as env:
        run = TrialRun(env, trial, controller or make_controller(spec), example, watch)
        while not run.advance():
            pass
        return run.result(time.perf_counter() - wall0)


class TrialRun:
    """One trial as a stepper over an open Env: `advance()` takes one physics step (the controller observes and
    acts, the recorder judges) and says whether the trial has finished. `run_trial` drives it to the end; the
    Gymnasium environment (dgrasp.gym) drives it a control tick at a time."""

    def __init__(self, env: Env, trial: int, controller: Controller, example: bool = False, watch=None):
        self.env, self.controller, self.watch, self.example = env, controller, watch, example
        first = env.reset(trial)
        self.recorder = Recorder(env, example)
        controller.report = self.recorder.on_decision
        self.done = False
        self.command = None
        self.last_step = first  # the latest StepResult (what the robot may know)
        self._guarded(lambda: setattr(self, "command", self._controller(controller.reset, env.robot, first)))

    def advance(self) -> bool:
        """One physics step; True once the trial has finished (further calls do nothing)."""
        if not self.done:
            self._guarded(self._step)
        return self.done

    def _step(self) -> None:
        controller = self.controller
        phase = controller.phase
        step = self.last_step = self.env.step(self.command)
        if self.watch is not None:
            self.watch(self.env.world, controller.view())
        self._controller(controller.observe, step)
        self.recorder.after_step(step, phase)
        self.command = self._controller(controller.act, step)

    def _controller(self, call, *args):
        """`call(*args)` on the controller; a numerical failure of a library it plans with (LIBRARY_ERRORS) ends the
        trial as a planner_error that keeps what it measured. Every other exception (a bug, in dgrasp or in how it
        calls a library) goes on to the batch, which records it as `error`."""
        try:
            return call(*args)
        except LIBRARY_ERRORS as exc:
            where = f"{type(exc).__module__}.{type(exc).__qualname__}"
            raise Stop(Failure.PLANNER_ERROR, f"{where} at t = {self.env.world.t:.3f} s: {first_line(exc)}") from exc

    def _guarded(self, action) -> None:
        """Run `action`; a Stop or a world error ends the trial with its failure, an outcome with the judgement."""
        try:
            action()
            if self.controller.outcome is not None:
                self.recorder.judge(self.controller.outcome)
                self.done = True
        except Stop as stop:
            self.recorder.fail(stop.reason, stop.detail)
            self.done = True
        except _world_error() as exc:
            self.recorder.fail(*_world_failure(exc, self.controller))
            self.done = True

    def conclude(self) -> bool:
        """Judge an outcome given to the controller from outside (the Gymnasium environment's); True if done."""
        if not self.done:
            self._guarded(lambda: None)
        return self.done

    def result(self, wall: float) -> TrialResult:
        """The trial's row (its end is now)."""
        t_end = self.env.world.t
        if self.example:
            _example_end(self.env, self.recorder, t_end, self.controller)
        return self.recorder.result(self.controller, t_end, wall)


def _world_error():
    from dgrasp.sim.world import WorldError

    return WorldError


def _world_failure(exc, controller: Controller) -> tuple[Failure, str]:
    """A world that left the meaningful state (non-finite numbers, the object off the table), in the trial's terms."""
    if exc.reason == "diverged":
        return Failure.DIVERGED, exc.detail
    if not controller.committed:
        failure = controller.gave_up()
        if failure == Failure.PLAN_ABANDONED:
            return failure, f"the object left the table after the plan was given up, none replacing it ({exc.detail})"
        return failure, f"the object left the table before an intercept was found ({exc.detail})"
    if controller.phase == Phase.LIFTING:
        return Failure.DROPPED, f"the object left the table during the lift ({exc.detail})"
    if controller.phase == Phase.WAITING:
        return Failure.MISSED, f"the object passed the waiting gripper and left the table ({exc.detail})"
    return Failure.MISSED, f"the object left the table ({exc.detail})"


def _example_end(env: Env, recorder: Recorder, t_end: float, controller: Controller) -> None:
    """The example's robot base, the carrier's true path up to the trial's end, where the object was when the
    profile first changed ("change") and when the predictor detected changes ("detected")."""
    import math

    import numpy as np

    bx, by, _ = env.world.model.base_xyz
    recorder.example.append(("robot", 0.0, float(bx), float(by), ""))
    path = env.world.path
    ts = np.arange(0.0, t_end, 0.02)
    recorder.example += [("truth", t, x, y, "") for t, (x, y) in zip(ts, path.position(ts), strict=True)]
    marks = [("change", path.profile.first_change)]
    predictor = getattr(controller, "predictor", None)
    marks += [("detected", d.t) for d in getattr(predictor, "detections", [])]
    for kind, t in marks:
        if not math.isnan(t) and t <= t_end:
            x, y = path.position(t)
            recorder.example.append((kind, float(t), float(x), float(y), ""))
