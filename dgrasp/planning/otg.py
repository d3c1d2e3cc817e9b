"""Online trajectory generation to moving targets (ruckig), pure: jerk-limited joint trajectories from the arm's
current state (position, velocity, acceleration) to a target position *and velocity*, within the joint's
position, velocity, acceleration and jerk limits.

A tracking controller re-plans one every control tick from the state its last trajectory commands at the moment the
new one takes effect, so consecutive trajectories join without a jump. Units: rad, rad/s, rad/s², rad/s³; s.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import ruckig

from dgrasp.errors import first_line

RANGE_MARGIN = 0.01  # rad: a trajectory keeps this inside each joint's range (the measured joints lead it by ~0.01)
STATE_MARGIN = 1e-4  # a start velocity or acceleration is clipped this fraction inside its limit (see `plan`)
RUCKIG_ERRORS = (ruckig.RuckigError,)  # ruckig's own failure (it derives from Exception, not RuntimeError)


@dataclass(frozen=True)
class Limits:
    """Per-joint limits: positions (lower, upper), velocity, acceleration, jerk."""

    lower: np.ndarray
    upper: np.ndarray
    v_max: np.ndarray
    a_max: np.ndarray
    j_max: np.ndarray


@dataclass(frozen=True)
class JointState:
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    @classmethod
    def at_rest(cls, q) -> JointState:
        q = np.asarray(q, dtype=float)
        return cls(q, np.zeros_like(q), np.zeros_like(q))


class OnlineTrajectory:
    """A ruckig trajectory with the interface the arm streams (sample, duration, q0, q1) plus `state(t)`.

    After `duration` it continues at the target velocity (extrapolated linearly, zero acceleration): a tracking
    target keeps moving, and the next plan arrives before this one is used up.
    """

    open_ended = True  # the arm keeps streaming it after `duration` (see dgrasp.sim.arm.Arm.follow)

    def __init__(self, trajectory: ruckig.Trajectory, start: JointState, target: JointState):
        self._trajectory = trajectory
        self.duration = float(trajectory.duration)
        self.start, self.target = start, target
        self.q0, self.q1 = start.q, target.q

    def state(self, t: float) -> JointState:
        """Joint positions, velocities and accelerations t seconds after the start."""
        if t >= self.duration:
            late = t - self.duration
            return JointState(self.target.q + self.target.qd * late, self.target.qd.copy(), np.zeros_like(self.q1))
        q, qd, qdd = self._trajectory.at_time(max(float(t), 0.0))
        return JointState(np.asarray(q), np.asarray(qd), np.asarray(qdd))

    def sample(self, t) -> tuple[np.ndarray, np.ndarray]:
        s = self.state(float(t))
        return s.q, s.qd


@dataclass(frozen=True)
class OTGResult:
    """A trajectory, or why there is none. `error` says the library failed on the input (ruckig raised or returned
    an error code: dgrasp's planner failed, not the motion) rather than the motion being infeasible (a target
    velocity over its limit, a joint that would leave its range). `wall_s` is the solve's wall time (s)."""

    trajectory: OnlineTrajectory | None
    wall_s: float
    reason: str = ""
    error: bool = False

    @property
    def ok(self) -> bool:
        return self.trajectory is not None


def plan(start: JointState, target: JointState, limits: Limits, minimum_duration: float = 0.0) -> OTGResult:
    """The time-optimal jerk-limited trajectory from `start` to `target` (at least `minimum_duration` long, s).

    The start velocity and acceleration are clipped to (1 − STATE_MARGIN) of their limits: a state taken from a
    trajectory in a saturated phase sits exactly at a limit (or a rounding beyond it), where ruckig 0.19 can fail
    to find a profile (it raised on a start acceleration of −20 rad/s² against a 20 rad/s² limit, and on every
    value within 3e-7 of it). Never raises: a library error is an OTGResult with `error` set.
    """
    t0 = time.perf_counter()
    n = len(start.q)
    if not all(np.all(np.isfinite(x)) for x in (start.q, start.qd, start.qdd, target.q, target.qd)):
        return OTGResult(None, time.perf_counter() - t0, "ruckig: a non-finite start or target state", error=True)
    if np.any(np.abs(target.qd) > limits.v_max):
        return OTGResult(None, time.perf_counter() - t0, "the target velocity exceeds a joint's limit")
    inner = 1.0 - STATE_MARGIN
    inp = ruckig.InputParameter(n)
    inp.current_position = start.q.tolist()
    inp.current_velocity = np.clip(start.qd, -inner * limits.v_max, inner * limits.v_max).tolist()
    inp.current_acceleration = np.clip(start.qdd, -inner * limits.a_max, inner * limits.a_max).tolist()
    inp.target_position, inp.target_velocity = target.q.tolist(), target.qd.tolist()
    inp.target_acceleration = [0.0] * n
    inp.max_velocity, inp.max_acceleration = limits.v_max.tolist(), limits.a_max.tolist()
    inp.max_jerk = limits.j_max.tolist()
    inp.max_position, inp.min_position = limits.upper.tolist(), limits.lower.tolist()
    inp.minimum_duration = float(minimum_duration) if minimum_duration > 0 else None
    trajectory = ruckig.Trajectory(n)
    try:
        result = ruckig.Ruckig(n).calculate(inp, trajectory)
    except (*RUCKIG_ERRORS, RuntimeError, ValueError) as exc:
        return OTGResult(None, time.perf_counter() - t0, f"ruckig: {first_line(exc)}", error=True)
    wall = time.perf_counter() - t0
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        return OTGResult(None, wall, f"ruckig: {result.name}", error=True)
    joint = _leaves_range(trajectory, limits)
    if joint is not None:
        return OTGResult(None, wall, f"ruckig: joint {joint + 1} would leave its range")
    return OTGResult(OnlineTrajectory(trajectory, start, target), wall)


def _leaves_range(trajectory: ruckig.Trajectory, limits: Limits) -> int | None:
    """The first joint (index) whose position on the trajectory goes outside [lower, upper], or None. Ruckig's
    community version takes position limits but does not enforce them; a joint driven into its range's end stops
    dead there."""
    for j, extrema in enumerate(trajectory.position_extrema):
        if extrema.max > limits.upper[j] - RANGE_MARGIN or extrema.min < limits.lower[j] + RANGE_MARGIN:
            return j
    return None
