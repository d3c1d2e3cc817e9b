"""The simulated arm: joints by name, streamed joint trajectories, and the gripper."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pybullet as pb
from pybullet_utils.bullet_client import BulletClient

from dgrasp.planning.trapezoid import Trapezoid
from dgrasp.sim import console_to_log
from dgrasp.sim.robots import RobotModel

SERIES_STEPS = 4096  # physics steps of a motion sampled at once: a longer one is sampled in chunks of this many


class Client(BulletClient):
    """A BulletClient that binds each PyBullet function to its client once: BulletClient builds a new
    functools.partial on every attribute access, which costs more than many of the calls it wraps (~10 µs)."""

    def __getattr__(self, name: str):
        attribute = super().__getattr__(name)
        if name != "disconnect" and isinstance(attribute, functools.partial):
            self.__dict__[name] = attribute  # found by normal lookup from now on
        return attribute


def new_client() -> Client:
    """A fresh DIRECT physics client (its connect message goes to the PyBullet log)."""
    with console_to_log():
        return Client(connection_mode=pb.DIRECT)


@dataclass(frozen=True)
class JointInfo:
    index: int
    name: str
    kind: int
    lower: float
    upper: float
    max_force: float
    max_velocity: float
    link_name: str


def joint_table(client: BulletClient, body: int) -> dict[str, JointInfo]:
    """Every joint of a body by name (named records instead of getJointInfo tuples)."""
    out = {}
    for j in range(client.getNumJoints(body)):
        info = client.getJointInfo(body, j)
        out[info[1].decode()] = JointInfo(
            j, info[1].decode(), info[2], info[8], info[9], info[10], info[11], info[12].decode()
        )
    return out


def load_robot(
    client: BulletClient,
    model: RobotModel,
    visual: bool = True,
    collision: bool = True,
    base_offset=(0.0, 0.0),
    floating: bool = False,
) -> tuple[int, dict[str, JointInfo], dict[str, int]]:
    """Load the robot's URDF at its base position plus `base_offset` (dx, dy) (m), with a fixed base (or, `floating`,
    a free one for dgrasp.sim.platform to drive); return (body, joints by name, link index by name).

    Kinematic clients need neither shape: the Panda's visual meshes alone cost ~100 MB and 0.4 s per client.
    """
    flags = pb.URDF_USE_SELF_COLLISION_EXCLUDE_ALL_PARENTS
    flags |= 0 if visual else pb.URDF_IGNORE_VISUAL_SHAPES
    flags |= 0 if collision else pb.URDF_IGNORE_COLLISION_SHAPES
    x, y, z = model.base_xyz
    position = [x + float(base_offset[0]), y + float(base_offset[1]), z]
    body = client.loadURDF(model.urdf_path, position, useFixedBase=not floating, flags=flags)
    joints = joint_table(client, body)
    links = {j.link_name: j.index for j in joints.values()}
    for name, value in model.fixed_joints:
        client.resetJointState(body, joints[name].index, value)
    return body, joints, links


class Arm:
    """The simulated arm in a World's client: streams trajectory targets to its position controllers each step."""

    def __init__(
        self,
        client: BulletClient,
        model: RobotModel,
        velocity_scale: float = 1.0,
        accel_scale: float = 1.0,
        visual: bool = True,
        collision: bool = True,
        dt: float | None = None,
        base_offset=(0.0, 0.0),
        floating: bool = False,
    ):
        """`dt`: the physics step (s) of the world that calls command() once a step; with it, a trajectory is
        sampled for all its steps at once (Trapezoid.sample_series). `base_offset`, `floating`: see load_robot."""
        self.client, self.model, self.dt = client, model, dt
        self.body, self.joints, self.links = load_robot(client, model, visual, collision, base_offset, floating)
        self.arm = [self.joints[n].index for n in model.arm_joints]
        self.fingers = [self.joints[n].index for n in model.finger_joints]
        self.ee = self.links[model.ee_link]
        self.v_max = np.asarray(model.v_max) * velocity_scale
        self.a_max = np.asarray(model.a_max) * accel_scale
        self._gains = {
            "forces": list(model.arm_force),
            "positionGains": [model.position_gain] * len(self.arm),
            "velocityGains": [model.velocity_gain] * len(self.arm),
        }
        self.clear()
        for j in self.fingers:
            self.client.changeDynamics(self.body, j, lateralFriction=1.0, spinningFriction=0.001)
        if len(self.fingers) == 2:
            # Couple the fingers so they stay symmetric: two force-limited position motors squeezing an object
            # are otherwise in neutral equilibrium and the pair drifts sideways (15 mm/s measured in a hold).
            gear = client.createConstraint(
                self.body, self.fingers[0], self.body, self.fingers[1], pb.JOINT_GEAR, [1, 0, 0], [0, 0, 0], [0, 0, 0]
            )
            client.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=100)

    def clear(self) -> None:
        """Forget every command: the state of a new Arm (the hold pose is sent again at the next command)."""
        self.motion: Trapezoid | None = None
        self.motion_start = 0.0
        self.servo = None  # a Cartesian velocity layer (dgrasp.sim.servo) that drives the arm instead of a motion
        self._holding = False  # the hold targets have been sent and nothing has changed since
        self.hold_q = np.asarray(self.model.ready, dtype=float)
        self.finger_target = self.model.finger_travel
        self.finger_speed = 0.1
        self.finger_force = 20.0
        self._series: tuple[list[float], list, list] | None = None  # step times, q and qd of the running motion
        self._step = 0
        self._fingers_sent: tuple | None = None  # PyBullet keeps motor targets: what was sent last

    def reset(self, q, opening: float | None = None) -> None:
        """Put the arm at joints q (rad) at rest, fingers at `opening` per finger (m, default fully open)."""
        q = np.asarray(q, dtype=float)
        for i, v in zip(self.arm, q, strict=True):
            self.client.resetJointState(self.body, i, float(v), 0.0)
        width = self.model.finger_travel if opening is None else opening
        for j in self.fingers:
            self.client.resetJointState(self.body, j, width, 0.0)
        self.hold_q, self.motion, self.servo, self.finger_target = q.copy(), None, None, width
        self._holding = False
        self._series, self._fingers_sent = None, None  # motor targets are not part of a restored state: resend

    def link_name(self, index: int) -> str:
        """A link's name from its index (-1 is the base)."""
        if index == -1:
            return "base"
        return next((name for name, i in self.links.items() if i == index), str(index))

    def q(self) -> np.ndarray:
        return np.array([s[0] for s in self.client.getJointStates(self.body, self.arm)])

    def qd(self) -> np.ndarray:
        return np.array([s[1] for s in self.client.getJointStates(self.body, self.arm)])

    def ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        state = self.client.getLinkState(self.body, self.ee, computeForwardKinematics=True)
        return np.array(state[4]), np.array(state[5])

    def finger_opening(self) -> float:
        """Distance between the finger pads' joints (m): the sum of both fingers' travel."""
        return float(sum(s[0] for s in self.client.getJointStates(self.body, self.fingers)))

    def plan(self, waypoints) -> Trapezoid:
        """A synchronised trapezoidal motion through joint waypoints within this arm's limits."""
        return Trapezoid.plan(waypoints, self.v_max, self.a_max)

    def follow(self, motion: Trapezoid, t_start: float) -> None:
        """Execute `motion`, starting at sim time t_start (s); targets are streamed by command(t). A motion that is
        `open_ended` goes on after its duration (a tracking trajectory keeps its final velocity until replaced)."""
        self.motion, self.motion_start, self.servo = motion, t_start, None
        self.hold_q = motion.q1.copy()
        self._holding = False
        self._series = None

    def drive(self, servo) -> None:
        """Let a Cartesian velocity layer stream the targets from now on (until the next `follow`)."""
        self.servo, self.motion = servo, None
        self._holding = False

    def commanded(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The joint positions and velocities the arm is commanded at sim time t (s)."""
        if self.servo is not None:
            return self.servo.q.copy(), self.servo.qd.copy()
        if self.motion is not None:
            return self.motion.sample(t - self.motion_start)
        return self.hold_q.copy(), np.zeros(len(self.arm))

    def moving(self, t: float) -> bool:
        if self.servo is not None:
            return True
        return self.motion is not None and (
            getattr(self.motion, "open_ended", False) or t < self.motion_start + self.motion.duration
        )

    def set_gripper(self, opening_per_finger: float, speed: float, force: float) -> None:
        """Drive each finger to `opening_per_finger` (m) at `speed` (m/s per finger) with `force` (N)."""
        self.finger_target = float(np.clip(opening_per_finger, 0.0, self.model.finger_travel))
        self.finger_speed, self.finger_force = speed, force
        self._holding = False

    def command(self, t: float) -> None:
        """Send this step's targets: the trajectory sample at t (s) or the hold pose, and the finger target."""
        if self.servo is not None:
            q, qd = self.servo.step()
        elif self.motion is not None:
            q, qd = self._sample(t)
            if t >= self.motion_start + self.motion.duration and not getattr(self.motion, "open_ended", False):
                self.motion = None
        elif self._holding:
            return  # PyBullet keeps motor targets: a hold already sent needs no resending every step
        else:
            q, qd = self.hold_q.tolist(), [0.0] * len(self.arm)
            self._holding = True
        self.client.setJointMotorControlArray(
            self.body, self.arm, pb.POSITION_CONTROL, targetPositions=q, targetVelocities=qd, **self._gains
        )
        target, force, speed = fingers = (self.finger_target, self.finger_force, self.finger_speed)
        if fingers != self._fingers_sent:  # PyBullet keeps these too: resent only when they change
            for j in self.fingers:
                self.client.setJointMotorControl2(
                    self.body, j, pb.POSITION_CONTROL, targetPosition=target, force=force, maxVelocity=speed
                )
            self._fingers_sent = fingers

    def _sample(self, t: float) -> tuple[list[float], list[float]]:
        """The running motion's targets at t (s), as lists: from the series sampled at the first step for every
        step to the motion's end (t advancing by dt), or sampled alone when t is not the series' next time."""
        if not hasattr(
            self.motion, "sample_series"
        ):  # an online trajectory (dgrasp.planning.otg): sampled step by step
            q, qd = self.motion.sample(t - self.motion_start)
            return q.tolist(), qd.tolist()
        series = self._series
        if series is None or self._step >= len(series[0]) or series[0][self._step] != t:
            ts, end = [t], self.motion_start + self.motion.duration
            while self.dt is not None and ts[-1] < end and len(ts) < SERIES_STEPS:  # a longer motion: in chunks
                ts.append(ts[-1] + self.dt)
            q, qd = self.motion.sample_series([x - self.motion_start for x in ts])
            series, self._step = (ts, q.tolist(), qd.tolist()), 0
            self._series = series
        i = self._step
        self._step += 1
        return series[1][i], series[2][i]
