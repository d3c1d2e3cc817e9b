"""The environment of one trial: it owns the World, the observer, the trial clock and the compute charging.

`reset(trial)` builds the world for trial i (seeded from SeedSequence([seed, i])), with the arm at the spec's
pre-grasp pose and the gripper open; `step(command)` applies the controller's commands and advances the physics one
step, returning what the robot may know (StepResult). The controller's handle on the robot is `robot` (its charged
kinematics); `world` is the simulator's truth, for the recorder and renderers only.

Compute: every charge to the trial's ledger (planning passes, IK solves, Think) keeps the robot's planning thread
busy for that long from the moment it was made; a command given while busy takes effect when it is free.
Perception runs beside it: an observation is available `cost` seconds after its sample (dgrasp.trial.observers).
"""

from __future__ import annotations

import atexit
import functools
import os
import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dgrasp.controllers.interface import FollowTrajectory, GraspVelocity, Perceive, SetGripper, StepResult, Think
from dgrasp.planning.compute import ComputeLedger
from dgrasp.spec import ExperimentSpec, sections_json
from dgrasp.trial.observers import make_observer

EPS = 1e-9  # s


def trial_rng(spec: ExperimentSpec, trial: int) -> np.random.Generator:
    """The one random generator of trial `trial`: seeded from SeedSequence([seed, trial])."""
    return np.random.default_rng(np.random.SeedSequence([spec.seed, trial]))


def world_rng(spec: ExperimentSpec, trial: int) -> np.random.Generator:
    """The generator of what trial `trial`'s world leaves to chance (a belt's pose, a speed profile's changes): the
    first child of the trial's SeedSequence([seed, trial]), so the trial's own draws (the start jitter, then the
    observation noise) are the same whatever the world draws."""
    return np.random.default_rng(np.random.SeedSequence([spec.seed, trial]).spawn(1)[0])


@functools.lru_cache(maxsize=8)
def _setting(key: str, plane: bool):
    from dgrasp.sim.kinematics import ArmResources
    from dgrasp.tpose import cache

    spec = ExperimentSpec.model_validate_json(key)  # the resources' sections only: `plane` says which table
    return ArmResources(spec), cache.plane(spec) if plane else cache.line_table(spec)


def setting_resources(spec: ExperimentSpec):
    """This process's (ArmResources, t_pose table or plane) for a setting: built once, shared by its trials."""
    from dgrasp.tpose.plane import uses_plane

    return _setting(sections_json(spec, "resources"), uses_plane(spec))


# Sections that never shape a World (they shape the robot's thinking, the batch or the observer's processing); every
# other section, present or future, is part of a world's key, so a new section can only cost a rebuild.
WORLD_FREE = {"name", "seed", "evaluate", "predictor", "planner", "controller", "gripper", "observer"}
MAX_IDLE_WORLDS = 3  # Worlds kept per process between trials (one per setting in use; a Panda with meshes ~100 MB)
_idle: OrderedDict[str, list] = OrderedDict()
_lock = threading.Lock()  # Dask may run trials in threads: each World is used by one trial at a time
# A forked worker does not use the parent's worlds (their clients are the parent's): it forgets them, unclosed.
os.register_at_fork(after_in_child=_idle.clear)


@dataclass
class WorldStats:
    """Worlds this process has built and restarted (for tests and the bench)."""

    built: int = 0
    restarted: int = 0


STATS = WorldStats()


def world_key(spec: ExperimentSpec, visual: bool | None) -> str:
    """Worlds built from specs with equal keys differ only in what World.restart sets per trial."""
    return f"visual={bool(visual)} " + spec.model_dump_json(exclude=WORLD_FREE)


def acquire_world(spec: ExperimentSpec, start_offset: float, visual: bool | None, path_rng=None):
    """A World for one trial: an idle one of this process with the same key, restarted (restoreState), or a new
    one. Either way the trial runs bit for bit as in a new World (tests/sim/test_world_reuse.py)."""
    from dgrasp.sim.world import World

    key = world_key(spec, visual)
    with _lock:
        worlds = _idle.get(key)
        world = worlds.pop() if worlds else None
        if worlds is not None and not worlds:
            del _idle[key]  # no empty lists: eviction takes from the oldest key that holds a world
    if world is not None:
        world.restart(spec, start_offset, path_rng)
        STATS.restarted += 1
        return world
    STATS.built += 1
    return World(spec, start_offset=start_offset, visual=visual, path_rng=path_rng)


def release_world(world, key: str) -> None:
    """Keep a World for the next trial of its setting; the least recently used beyond MAX_IDLE_WORLDS are closed."""
    evicted = []
    with _lock:
        _idle.setdefault(key, []).append(world)
        _idle.move_to_end(key)
        while sum(len(w) for w in _idle.values()) > MAX_IDLE_WORLDS:
            oldest = next(iter(_idle))
            if _idle[oldest]:
                evicted.append(_idle[oldest].pop(0))
            if not _idle[oldest]:
                del _idle[oldest]
    for old in evicted:
        old.close()


@atexit.register
def close_idle_worlds() -> None:
    """Close every World kept for reuse in this process (at exit too: before PyBullet itself goes)."""
    with _lock:
        worlds = [w for ws in _idle.values() for w in ws]
        _idle.clear()
    for world in worlds:
        world.close()


class Env:
    """One trial at a time of `spec`. Use as a context manager, or call close()."""

    def __init__(self, spec: ExperimentSpec, visual: bool | None = None, reuse: bool = True):
        """`reuse`: take the world from this process's idle worlds and give it back at close (else a new World
        per trial, closed at close)."""
        self.spec, self.visual, self.reuse = spec, visual, reuse
        self.res, self.table = setting_resources(spec)
        self.world = None
        self._reusable = False

    def reset(self, trial: int) -> StepResult:
        """Build trial `trial`'s world; the first StepResult is at the start of the carrier's ramp (t < 0)."""
        from dgrasp.sim.kinematics import Kinematics
        from dgrasp.sim.world import World

        self.close()
        spec = self.spec
        self.trial, self.rng = trial, trial_rng(spec, trial)
        self.start_offset = float(self.rng.uniform(-spec.evaluate.start_jitter, spec.evaluate.start_jitter))
        path_rng = world_rng(spec, trial)
        if self.reuse:
            self.world = acquire_world(spec, self.start_offset, self.visual, path_rng)
        else:
            self.world = World(spec, start_offset=self.start_offset, visual=self.visual, path_rng=path_rng)
        self._reusable = self.reuse
        self.ledger = ComputeLedger(self.res.compute_model())
        self.robot = Kinematics(self.res, self.table, self.ledger, self.world.arm.q)
        self.robot.grasp = self.world.grasp  # synthesised for this trial's object and gripper
        self.observer = make_observer(spec, self.rng, self.world)
        self.world.arm.reset(self.res.q_pregrasp)
        self.world.arm.set_gripper(spec.gripper.max_opening / 2, 1.0, spec.gripper.force)
        self.pending: list = []
        self.perceiving = True
        self.busy_until, self._accounted = -np.inf, 0.0
        return StepResult(self.world.t)

    @property
    def t(self) -> float:
        return self.world.t

    def step(self, command=None) -> StepResult:
        """Apply `command` (one, a sequence, or None), advance one physics step, and perceive."""
        self._account()
        if command is not None:
            for c in command if isinstance(command, tuple | list) or isinstance(command, Sequence) else (command,):
                self._apply(c)
        try:
            self.world.step()
        except BaseException as exc:  # a world with non-finite numbers (or in an unknown state) is not kept
            self._reusable = self._reusable and getattr(exc, "reason", "") == "out_of_workspace"
            raise
        t = self.world.t
        missed = 0
        if self.perceiving and self.observer.due(t) and t >= 0:
            obs = self.observer.observe(self.world)
            if obs is None:
                missed = 1
            else:
                self.pending.append(obs)
        released = []
        while self.pending and self.pending[0].ready <= t + EPS:
            released.append(self.pending.pop(0))
        return StepResult(t, tuple(released), missed, self.world.arm.moving(t), self.busy_until)

    def _account(self) -> None:
        """Compute charged since the last step occupies the planning thread from now (or from when it frees)."""
        owed = self.ledger.charged_s - self._accounted
        if owed > 0:
            self.busy_until = max(self.busy_until, self.world.t) + owed
            self._accounted = self.ledger.charged_s

    def _apply(self, command) -> None:
        arm = self.world.arm
        if isinstance(command, FollowTrajectory):
            start = self.world.t if command.start is None else command.start
            arm.follow(command.motion, self.busy_until if start < self.busy_until - EPS else start)
        elif isinstance(command, GraspVelocity):
            self._velocity(command)
        elif isinstance(command, SetGripper):
            arm.set_gripper(command.opening, command.speed, command.force)
        elif isinstance(command, Perceive):
            self.perceiving = command.on
        elif isinstance(command, Think):
            self.ledger.charge_think(command.seconds)
            self._account()
        else:
            raise TypeError(f"unknown command {command!r}")

    def _velocity(self, command: GraspVelocity) -> None:
        """Drive the arm by grasp-frame velocity from its commanded state now (continuing any trajectory smoothly)."""
        from dgrasp.sim.servo import VelocityServo

        arm = self.world.arm
        if arm.servo is None:
            q, qd = arm.commanded(self.world.t)
            arm.drive(VelocityServo(self.res.ik, self.robot.limits, self.ledger, q, qd, self.world.dt))
        arm.servo.set(command.linear, command.yaw_rate)

    def proprioception(self) -> dict:
        """The robot's own state: arm joints (rad) and velocities (rad/s), finger opening (m)."""
        arm = self.world.arm
        return {"q": arm.q(), "qd": arm.qd(), "opening": arm.finger_opening()}

    def grasp_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """The robot's own grasp frame now: position (m, table frame) and quaternion (x, y, z, w)."""
        return self.world.arm.ee_pose()

    def close(self, keep: bool = True) -> None:
        """End the trial: its world goes back to the idle worlds for reuse (or, unreusable or with `keep` False,
        is closed)."""
        if self.world is not None:
            if self._reusable and keep:
                release_world(self.world, world_key(self.spec, self.visual))
            else:
                self.world.close()
            self.world = None

    def __enter__(self) -> Env:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
