"""The records that cross the environment/controller seam (pure data): commands in, step results out.

A controller returns one command, a tuple of them, or None (carry on) after every step. A command given while the
robot's planning thread is still busy with charged compute takes effect when it is free (`StepResult.busy_until`):
the world never waits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dgrasp.planning.trapezoid import Trapezoid


@dataclass(frozen=True)
class FollowTrajectory:
    """Stream a joint trajectory to the arm's position controllers, from `start` (s; None: as soon as possible)."""

    motion: Trapezoid
    start: float | None = None


@dataclass(frozen=True)
class SetGripper:
    """Drive each finger to `opening` (m per finger) at `speed` (m/s per finger) with `force` (N)."""

    opening: float
    speed: float
    force: float


@dataclass(frozen=True)
class GraspVelocity:
    """Move the grasp frame at `linear` velocity (m/s, table frame) and `yaw_rate` (rad/s) until the next command;
    the arm's Cartesian velocity layer (dgrasp.sim.servo) turns it into joint targets every physics step, within
    the joint limits, keeping the gripper pointing down."""

    linear: tuple[float, float, float]
    yaw_rate: float = 0.0


@dataclass(frozen=True)
class Think:
    """Let the world run for `seconds` of compute (charged to the sim clock) before anything else happens."""

    seconds: float


@dataclass(frozen=True)
class Perceive:
    """Switch the robot's perception on or off (it is off while the fingers close and the arm lifts)."""

    on: bool


Command = FollowTrajectory | SetGripper | GraspVelocity | Think | Perceive


@dataclass(frozen=True)
class Observation:
    """One observed object position: (x, y) in the table frame (m) sampled at sim time t (s), usable from `ready`;
    `yaw` the object frame's yaw (rad; NaN when the observer does not see it), known modulo `yaw_period` (rad:
    2π, or π when the observer cannot tell the object's ends apart)."""

    t: float
    x: float
    y: float
    ready: float
    yaw: float = float("nan")
    yaw_period: float = math.pi


@dataclass(frozen=True)
class StepResult:
    """What the robot may know after a step: the clock (s), the observations that became available during it,
    how many perception frames it took without seeing the object, whether the commanded trajectory still runs, and
    until when (s) the planning thread is busy with compute already charged."""

    t: float
    observations: tuple[Observation, ...] = ()
    missed: int = 0
    moving: bool = False
    busy_until: float = -np.inf
