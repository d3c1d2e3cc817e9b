"""The agent's side of the Gymnasium environment: the controller that turns actions into commands, and the
observation it builds from what the robot may know (pure: no world, no truth).

Action (a Box of 5 in [-1, 1], float32): the grasp frame's linear velocity vx, vy, vz in units of LINEAR_MAX
(m/s, table frame), its yaw rate in units of YAW_RATE_MAX (rad/s) and a gripper command (> 0 close, ≤ 0 open).
Out-of-bounds values are clipped to the Box; the arm's Cartesian velocity layer (dgrasp.sim.servo) then keeps the
joints within their velocity, acceleration and range limits.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from dgrasp.controllers.base import Controller, Phase
from dgrasp.controllers.grasp_frame import grasp_yaw
from dgrasp.controllers.interface import GraspVelocity, Observation, SetGripper, StepResult

ACTION_NAMES = ("vx", "vy", "vz", "yaw_rate", "gripper")
LINEAR_MAX = 1.0  # m/s: the action's bound on each linear component
YAW_RATE_MAX = math.pi  # rad/s: the action's bound on the yaw rate
EPS = 1e-9


def checked_action(action) -> np.ndarray:
    """The action as 5 float64s clipped to the Box [-1, 1]; ValueError naming the component for a wrong shape or a
    non-finite value."""
    try:
        a = np.asarray(action, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"action: expected 5 numbers {ACTION_NAMES}, got {action!r} ({exc})") from None
    if a.shape != (len(ACTION_NAMES),):
        raise ValueError(f"action: expected shape (5,) {ACTION_NAMES}, got shape {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"action[{i}] ({ACTION_NAMES[i]}): not a finite number ({a[i]})")
    return np.clip(a, -1.0, 1.0)


class ObservationBuffer:
    """The last `n` observations the robot has received (from each StepResult), and when the first was sampled."""

    def __init__(self, n: int):
        self.n = n
        self.recent: deque[Observation] = deque(maxlen=n)
        self.t_first = math.nan

    def extend(self, step: StepResult) -> None:
        if step.observations and math.isnan(self.t_first):
            self.t_first = step.observations[0].t
        self.recent.extend(step.observations)


class ActionController(Controller):
    """A controller driven from outside: `set_action` before each control tick. Phases: RAMP (before t = 0),
    WAITING (fingers open: the arm must not touch the table or the carrier), CLOSING (fingers closed: no contact
    checks). It never finishes by itself: the Gymnasium environment judges success and drops."""

    def __init__(self, spec):
        super().__init__(spec)
        self.closed = False
        self.pending: list = []

    def reset(self, robot, first: StepResult):
        self.robot = robot
        return None

    def act(self, step: StepResult):
        if step.t >= -EPS:
            self.phase = Phase.CLOSING if self.closed else Phase.WAITING
        out, self.pending = self.pending, []
        return tuple(out) or None

    def set_action(self, a: np.ndarray) -> None:
        """Commands for a checked action (see checked_action), applied at the next physics step."""
        g = self.spec.gripper
        linear = tuple(float(v) * LINEAR_MAX for v in a[:3])
        self.pending = [GraspVelocity(linear, float(a[3]) * YAW_RATE_MAX)]
        close = bool(a[4] > 0)
        if close != self.closed:
            opening = 0.0 if close else g.max_opening / 2
            self.pending.append(SetGripper(opening, g.velocity / 2, g.force))
            self.closed = close

    @property
    def committed(self) -> bool:
        return self.phase != Phase.RAMP


def observation_keys(n: int, n_joints: int) -> dict[str, int]:
    """Every key of the observation Dict and its length (each a 1-D float32 Box)."""
    return {
        "object_x": n,  # the last n observed object positions, newest first (m, table frame)
        "object_y": n,
        "object_age": n,  # how long ago each was sampled (s)
        "object_valid": n,  # 1 for a slot that holds an observation, 0 for an empty one
        "object_yaw": n,  # each observation's object yaw (rad, in [-π, π]; 0 where the observer saw none)
        "object_yaw_valid": n,  # 1 where the observer reported a yaw (ground truth always; the camera on a long axis)
        "joint_pos": n_joints,  # rad
        "joint_vel": n_joints,  # rad/s
        "grasp_pose": 4,  # the grasp frame's x, y, z (m) and yaw (rad)
        "gripper_width": 1,  # the finger opening (m)
        "time_since_first": 1,  # sim time since the first observation (s; 0 before it)
    }


def observe(buffer: ObservationBuffer, t: float, proprio: dict, grasp: tuple) -> dict:
    """The observation Dict at sim time t from the robot's observations and its own state."""
    n = buffer.n
    recent = list(buffer.recent)[::-1]
    k = len(recent)
    xs, ys, ages, valid, yaws, yaw_valid = (np.zeros(n, dtype=np.float32) for _ in range(6))
    xs[:k] = [o.x for o in recent]
    ys[:k] = [o.y for o in recent]
    ages[:k] = [t - o.t for o in recent]
    valid[:k] = 1.0
    seen = [math.isfinite(o.yaw) for o in recent]
    yaws[:k] = [math.remainder(o.yaw, 2 * math.pi) if ok else 0.0 for o, ok in zip(recent, seen, strict=True)]
    yaw_valid[:k] = seen
    position, quaternion = grasp
    since = 0.0 if math.isnan(buffer.t_first) else t - buffer.t_first
    return {
        "object_x": xs,
        "object_y": ys,
        "object_age": ages,
        "object_valid": valid,
        "object_yaw": yaws,
        "object_yaw_valid": yaw_valid,
        "joint_pos": np.asarray(proprio["q"], dtype=np.float32),
        "joint_vel": np.asarray(proprio["qd"], dtype=np.float32),
        "grasp_pose": np.array([*position, grasp_yaw(quaternion)], dtype=np.float32),
        "gripper_width": np.array([proprio["opening"]], dtype=np.float32),
        "time_since_first": np.array([since], dtype=np.float32),
    }
