"""Baseline policies on the Gymnasium API: functions of the observation alone (no simulator state).

`TrackPolicy` is the tracking controller's idea (dgrasp.controllers.track) through the environment's action: fit the
last observed positions with a line (velocity and position now), steer the grasp frame at the object's velocity
plus a gain times the remaining error, descend once above it, close at grasp height, lift while braking to rest.
It knows the task (the spec: grasp height, gripper timing), never the world. `RandomPolicy` samples the action Box.
"""

from __future__ import annotations

import math

import numpy as np

from dgrasp.controllers.reference import nearest_equivalent
from dgrasp.gym.agent import LINEAR_MAX, YAW_RATE_MAX
from dgrasp.motion import grasp_height
from dgrasp.timing import gripper_close_time

SETTLE = 0.1  # s after the fingers reach the object's width before the lift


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

    def __init__(self, spec, control_hz: float = 30.0, gain: float = 8.0, approach: float = 0.05):
        self.dt = 1.0 / control_hz
        self.gain, self.approach_height = gain, approach
        self.z_grasp = grasp_height(spec)
        self.close_s = gripper_close_time(spec.gripper.max_opening, spec.object.size, spec.gripper.velocity)
        self.lift_z = self.z_grasp + spec.arm.lift_height
        self.descend_speed, self.lift_speed, self.brake = 0.3, 0.3, 3.0
        self.reset()

    def reset(self) -> None:
        self.stage, self.streak, self.t_stage = "approach", 0, 0.0
        self.v_carry = np.zeros(2)

    def _fit(self, obs: dict):
        """(position now + one tick, velocity) of the object from a least-squares line through the valid
        observations, or None with fewer than 4."""
        valid = obs["object_valid"] > 0.5
        if valid.sum() < 4:
            return None
        ages = obs["object_age"][valid].astype(float)
        xy = np.stack([obs["object_x"][valid], obs["object_y"][valid]], axis=1).astype(float)
        A = np.stack([np.ones_like(ages), -ages], axis=1)  # position(age) = p_now − v·age
        coef, *_ = np.linalg.lstsq(A, xy, rcond=None)
        return coef[0] + coef[1] * self.dt, coef[1]

    def __call__(self, obs: dict) -> np.ndarray:
        t = float(obs["time_since_first"][0])
        pose = obs["grasp_pose"].astype(float)
        fit = self._fit(obs) if self.stage in ("approach", "descend") else None
        if self.stage in ("approach", "descend") and fit is None:
            return np.array([0.0, 0.0, 0.0, 0.0, -1.0], dtype=np.float32)
        if fit is not None:
            target_xy, v = fit
            self.v_carry = v
        else:
            target_xy, v = pose[:2], self._carried(t)
        z_goal, vz = self._height(t, pose, target_xy)
        linear = np.array([*(v + self.gain * (target_xy - pose[:2])), vz + self.gain * (z_goal - pose[2])])
        heading = math.atan2(v[1], v[0]) if np.linalg.norm(v) > 1e-3 else pose[3]
        yaw_error = nearest_equivalent(heading, pose[3]) - pose[3] if self.stage != "lift" else 0.0
        close = self.stage in ("close", "lift")
        return np.array(
            [*(linear / LINEAR_MAX), self.gain * yaw_error / YAW_RATE_MAX, 1.0 if close else -1.0], dtype=np.float32
        ).clip(-1, 1)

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
            self.streak = self.streak + 1 if error < 0.006 else 0
            if self.streak >= 3:
                self.stage, self.t_stage = "descend", t
            return self.z_grasp + self.approach_height, 0.0
        if self.stage == "descend":
            z = max(self.z_grasp, self.z_grasp + self.approach_height - self.descend_speed * (t - self.t_stage))
            if pose[2] < self.z_grasp + 0.004 and error < 0.008:
                self.stage, self.t_stage = "close", t
            return z, -self.descend_speed if z > self.z_grasp else 0.0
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
