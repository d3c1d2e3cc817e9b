"""Baseline policies on the Gymnasium API: functions of the observation alone (no simulator state).

`TrackPolicy` is the tracking controller's idea (dgrasp.controllers.track) through the environment's action: fit the
observed positions (position and velocity a tick ahead), steer the grasp frame at the object's velocity
plus a gain times the remaining error, descend once above it, close at grasp height, lift while braking to rest.
It remembers the observations of the last `memory_s` (a quadratic fit: the velocity and the heading's rate are fed
forward). It knows the task (the spec: grasp height, gripper timing), never the world. `RandomPolicy` samples the
action Box.
"""

from __future__ import annotations

import math

import numpy as np

from dgrasp.controllers.grasp_frame import nearest_equivalent
from dgrasp.gym.agent import LINEAR_MAX, YAW_RATE_MAX
from dgrasp.planning.plans import grasp_height
from dgrasp.planning.trapezoid import gripper_close_time

SETTLE = 0.1  # s after the fingers reach the object's width before the lift
WRIST_RANGE = 2.5  # rad: the grasp yaw is chosen to keep the last joint within this of zero
ON_TOL = 0.008  # m: the descent starts after three ticks this close to the object, sideways
DESCENT_TURN = 0.4  # rad: the descent starts only with this much of the wrist's range left
SAME_SAMPLE = 2e-3  # s: observations whose sample times (from float32 ages) differ less are one


class RandomPolicy:
    """Uniform actions from the Box (seeded)."""

    def __init__(self, action_space, seed: int = 0):
        self.space = action_space
        self.space.seed(seed)

    def reset(self) -> None:
        pass

    def __call__(self, obs: dict) -> np.ndarray:
        return self.space.sample()


class TrackPolicy:
    """Observation → action for `DynamicGraspEnv` (see the module docstring); `reset()` at every episode."""

    def __init__(self, spec, control_hz: float = 30.0, gain: float = 8.0, approach: float = 0.05, memory_s=0.3):
        self.dt = 1.0 / control_hz
        self.gain, self.approach_height, self.memory_s = gain, approach, memory_s
        self.z_grasp = grasp_height(spec)
        self.close_s = gripper_close_time(spec.gripper.max_opening, spec.object.size, spec.gripper.velocity)
        self.lift_z = self.z_grasp + spec.arm.lift_height
        self.descend_speed, self.lift_speed, self.brake = 0.3, 0.3, 3.0
        self.reset()

    def reset(self) -> None:
        self.stage, self.streak, self.t_stage = "approach", 0, 0.0
        self.v_carry = np.zeros(2)
        self.wrist = 0.0
        self.seen: dict[float, tuple[float, float]] = {}  # sample time (s since the first) -> (x, y)

    def _remember(self, obs: dict, t: float) -> None:
        """Keep every observation of the last `memory_s` (the observation holds only the latest few)."""
        columns = (obs["object_x"], obs["object_y"], obs["object_age"], obs["object_valid"])
        for x, y, age, valid in zip(*columns, strict=True):
            ts = t - float(age)
            if valid > 0.5 and all(abs(ts - seen) > SAME_SAMPLE for seen in self.seen):
                self.seen[ts] = (float(x), float(y))
        self.seen = {ts: xy for ts, xy in self.seen.items() if ts >= t - self.memory_s}

    def _fit(self, obs: dict, t: float):
        """(position, velocity, heading rate) of the object one tick ahead, from a least-squares quadratic through
        the remembered observations (a line while they span under half the memory), or None with fewer than 4."""
        self._remember(obs, t)
        if len(self.seen) < 4:
            return None
        ts = np.array(list(self.seen)) - t - self.dt  # time relative to one tick ahead (s)
        xy = np.array(list(self.seen.values()))
        degree = 2 if ts.max() - ts.min() >= self.memory_s / 2 and len(ts) >= 8 else 1
        A = np.vander(ts, degree + 1, increasing=True)
        coef, *_ = np.linalg.lstsq(A, xy, rcond=None)
        v = coef[1]
        acc = 2 * coef[2] if degree == 2 else np.zeros(2)
        speed2 = float(v @ v)
        heading_rate = float(v[0] * acc[1] - v[1] * acc[0]) / speed2 if speed2 > 1e-6 else 0.0
        return coef[0], v, heading_rate

    def __call__(self, obs: dict) -> np.ndarray:
        t = float(obs["time_since_first"][0])
        pose = obs["grasp_pose"].astype(float)
        tracking = self.stage in ("approach", "descend", "close")  # the fit is followed until the lift
        fit = self._fit(obs, t) if tracking else None
        if tracking and fit is None:
            return np.array([0.0, 0.0, 0.0, 0.0, -1.0], dtype=np.float32)
        heading_rate = 0.0
        if fit is not None:
            target_xy, v, heading_rate = fit
            self.v_carry = v
        else:
            target_xy, v = pose[:2], self._carried(t)
        self.wrist = float(obs["joint_pos"][-1])
        z_goal, vz = self._height(t, pose, target_xy)
        linear = np.array([*(v + self.gain * (target_xy - pose[:2])), vz + self.gain * (z_goal - pose[2])])
        yaw_rate = 0.0
        if tracking and np.linalg.norm(v) > 1e-3:
            heading = math.atan2(v[1], v[0])
            if self.stage == "approach":
                target = self._yaw(heading, pose[3], float(obs["joint_pos"][-1]))
            else:  # no quarter-turn swap once descending
                target = nearest_equivalent(heading, pose[3])
            yaw_rate = heading_rate + self.gain * (target - pose[3]) if self.stage != "close" else heading_rate
        close = self.stage in ("close", "lift")
        action = [*(linear / LINEAR_MAX), yaw_rate / YAW_RATE_MAX, 1.0 if close else -1.0]
        return np.array(action, dtype=np.float32).clip(-1, 1)

    @staticmethod
    def _yaw(heading: float, yaw: float, wrist: float) -> float:
        """The grasp yaw: the heading's quarter-turn equivalent nearest the hand's yaw that keeps the last joint (which
        turns the hand about the vertical, against the yaw) within WRIST_RANGE."""
        options = [nearest_equivalent(heading, yaw) + k * math.pi / 2 for k in (0, -1, 1, -2, 2)]
        inside = [y for y in options if abs(wrist - (y - yaw)) <= WRIST_RANGE]
        return min(inside or options, key=lambda y: abs(y - yaw))

    def _carried(self, t: float) -> np.ndarray:
        """After the close: the object's last velocity, braking to rest at `brake` m/s² once the lift starts."""
        if self.stage != "lift":
            return self.v_carry
        speed = float(np.linalg.norm(self.v_carry))
        if speed < 1e-9:
            return self.v_carry
        left = max(speed - self.brake * (t - self.t_stage), 0.0)
        return self.v_carry * (left / speed)

    def _height(self, t: float, pose: np.ndarray, target_xy) -> tuple[float, float]:
        """The stage machine on the height: (z goal, feed-forward vz)."""
        error = float(np.linalg.norm(target_xy - pose[:2]))
        if self.stage == "approach":
            room = abs(self.wrist) <= WRIST_RANGE - DESCENT_TURN  # the wrist can follow the object down
            self.streak = self.streak + 1 if error < ON_TOL and room else 0
            if self.streak >= 3:
                self.stage, self.t_stage = "descend", t
            return self.z_grasp + self.approach_height, 0.0
        if self.stage == "descend":
            z = max(self.z_grasp, self.z_grasp + self.approach_height - self.descend_speed * (t - self.t_stage))
            if pose[2] < self.z_grasp + 0.004 and error < 0.008:
                self.stage, self.t_stage = "close", t
            near = z - self.z_grasp < self.descend_speed * self.dt  # no feed-forward into the last tick: no overshoot
            return z, 0.0 if near else -self.descend_speed
        if self.stage == "close":
            if t - self.t_stage >= self.close_s + SETTLE:
                self.stage, self.t_stage = "lift", t
            return self.z_grasp, 0.0
        z = min(self.lift_z, self.z_grasp + self.lift_speed * (t - self.t_stage))
        return z, self.lift_speed if z < self.lift_z else 0.0


def run_episodes(env, policy, seeds) -> list[dict]:
    """Run one episode per seed; each episode's final info (with its `result` row) and length in steps."""
    out = []
    for seed in seeds:
        obs, info = env.reset(seed=int(seed))
        policy.reset()
        steps, done = 0, False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            steps, done = steps + 1, terminated or truncated
        out.append({**info, "steps": steps})
    return out
