"""The arm: joints by name, verified IK on a kinematic shadow client, streamed trajectories, and the gripper."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pybullet as pb
from pybullet_utils.bullet_client import BulletClient

from dgrasp.sim import console_to_log
from dgrasp.sim.robots import RobotModel, down_quaternion
from dgrasp.timing import Trapezoid


def new_client() -> BulletClient:
    """A fresh DIRECT physics client (its connect message goes to the PyBullet log)."""
    with console_to_log():
        return BulletClient(connection_mode=pb.DIRECT)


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
    client: BulletClient, model: RobotModel, visual: bool = True, collision: bool = True
) -> tuple[int, dict[str, JointInfo], dict[str, int]]:
    """Load the robot's URDF with a fixed base; return (body, joints by name, link index by name).

    Kinematic clients need neither shape: the Panda's visual meshes alone cost ~100 MB and 0.4 s per client.
    """
    flags = pb.URDF_USE_SELF_COLLISION_EXCLUDE_ALL_PARENTS
    flags |= 0 if visual else pb.URDF_IGNORE_VISUAL_SHAPES
    flags |= 0 if collision else pb.URDF_IGNORE_COLLISION_SHAPES
    body = client.loadURDF(model.urdf_path, list(model.base_xyz), useFixedBase=True, flags=flags)
    joints = joint_table(client, body)
    links = {j.link_name: j.index for j in joints.values()}
    for name, value in model.fixed_joints:
        client.resetJointState(body, joints[name].index, value)
    return body, joints, links


@dataclass(frozen=True)
class IKResult:
    """The answer of one IK solve: `q` the arm joints (rad), `error` the FK position error (m) and orientation
    error (rad) of that answer, `success` whether both are within tolerance, and the effort spent."""

    q: np.ndarray
    position_error: float
    orientation_error: float
    success: bool
    iterations: int
    wall_s: float
    yaw: float = 0.0
    timed_out: bool = False


class IKSolver:
    """Inverse kinematics on a kinematic shadow client of its own: the simulated arm is never disturbed.

    PyBullet's calculateInverseKinematics can miss by centimetres in one call; the solver re-calls it from its own
    answer until forward kinematics confirms the pose within `tol`, and reports a miss as unreachable.
    """

    def __init__(self, model: RobotModel, tol: float = 1e-4, angle_tol: float = 1e-3):
        self.model, self.tol, self.angle_tol = model, tol, angle_tol
        self.client = new_client()
        self.body, joints, links = load_robot(self.client, model, visual=False, collision=False)
        self.ee = links[model.ee_link]
        movable = [j for j in joints.values() if j.kind in (pb.JOINT_REVOLUTE, pb.JOINT_PRISMATIC)]
        self.movable = [j.index for j in movable]
        self.arm = [joints[n].index for n in model.arm_joints]
        self.arm_slots = [self.movable.index(i) for i in self.arm]
        self.lower = np.array([j.lower if j.upper > j.lower else -2 * np.pi for j in movable])
        self.upper = np.array([j.upper if j.upper > j.lower else 2 * np.pi for j in movable])
        self.rest = np.array([self.client.getJointState(self.body, i)[0] for i in self.movable])
        self.arm_lower = self.lower[self.arm_slots]
        self.arm_upper = self.upper[self.arm_slots]
        self.calls = 0  # solve() calls made: what the compute ledger must have charged

    def close(self) -> None:
        if self.client is not None:
            self.client.disconnect()
            self.client = None

    def set_arm(self, q: np.ndarray) -> None:
        for i, v in zip(self.arm, q, strict=True):
            self.client.resetJointState(self.body, i, float(v))

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grasp-frame position (m) and quaternion (x, y, z, w) for arm joints q, in the table frame."""
        self.set_arm(q)
        state = self.client.getLinkState(self.body, self.ee, computeForwardKinematics=True)
        return np.array(state[4]), np.array(state[5])

    def solve(
        self,
        position,
        yaw: float,
        seed: np.ndarray,
        max_iterations: int = 20,
        timeout: float | None = None,
        both_yaws: bool = True,
    ) -> IKResult:
        """Arm joints that put the grasp frame at `position` (m) pointing down with its x axis at `yaw` (rad).

        The gripper is symmetric, so yaw and yaw + π are both tried and the answer nearer `seed` is kept. `seed`
        (arm joints) is the start and the null-space rest pose. Each try stops after `max_iterations` re-calls,
        or once `timeout` wall seconds have passed if given.
        """
        start = time.perf_counter()
        self.calls += 1
        yaws = (yaw, yaw + np.pi) if both_yaws else (yaw,)
        tries = [self._solve_one(position, y, seed, max_iterations, start, timeout) for y in yaws]
        return best_answer(tries, seed, time.perf_counter() - start)

    def _solve_one(self, position, yaw, seed, max_iterations, start, timeout) -> IKResult:
        target = np.asarray(position, dtype=float).tolist()
        quat = down_quaternion(yaw)
        rest = self.rest.copy()
        rest[self.arm_slots] = seed
        self.set_arm(seed)
        # One null-space call keeps the posture near the seed; plain damped least squares then converges fast.
        sol = self.client.calculateInverseKinematics(
            self.body,
            self.ee,
            target,
            quat,
            lowerLimits=self.lower.tolist(),
            upperLimits=self.upper.tolist(),
            jointRanges=(self.upper - self.lower).tolist(),
            restPoses=rest.tolist(),
            maxNumIterations=20,
            residualThreshold=1e-6,
        )
        q = np.asarray(sol)[self.arm_slots]
        pos_err = ang_err = np.inf
        iterations = 1
        while True:
            pos, orn = self.forward(q)
            pos_err = float(np.linalg.norm(pos - target))
            ang_err = quaternion_angle(orn, quat)
            converged = pos_err < self.tol and ang_err < self.angle_tol
            out_of_time = timeout is not None and time.perf_counter() - start > timeout
            if converged or iterations >= max_iterations or out_of_time:
                break
            sol = self.client.calculateInverseKinematics(
                self.body,
                self.ee,
                target,
                quat,
                jointDamping=[1e-3] * len(self.movable),
                maxNumIterations=50,
                residualThreshold=1e-7,
            )
            q = np.asarray(sol)[self.arm_slots]
            iterations += 1
        within = bool(np.all(q >= self.arm_lower) and np.all(q <= self.arm_upper))
        return IKResult(q, pos_err, ang_err, bool(converged and within), iterations, 0.0, yaw)


def best_answer(tries: list[IKResult], seed: np.ndarray, wall: float) -> IKResult:
    """Of the answers for several yaws, the successful one nearest `seed` (else the least wrong), with the effort
    of all of them."""
    ok = [r for r in tries if r.success]
    best = min(ok or tries, key=lambda r: np.abs(r.q - seed).max() if r.success else r.position_error)
    iterations = sum(r.iterations for r in tries)
    return IKResult(best.q, best.position_error, best.orientation_error, best.success, iterations, wall, best.yaw)


def timed_out_answer(seed: np.ndarray, yaw: float) -> IKResult:
    """The answer of a solve that was not made because the candidate's IK time budget ran out."""
    return IKResult(np.asarray(seed, dtype=float), np.inf, np.inf, False, 0, 0.0, yaw, timed_out=True)


def quaternion_angle(a, b) -> float:
    """Angle between two orientations given as quaternions (rad)."""
    d = abs(float(np.dot(a, b))) / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(2 * np.arccos(min(1.0, d)))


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
    ):
        self.client, self.model = client, model
        self.body, self.joints, self.links = load_robot(client, model, visual=visual, collision=collision)
        self.arm = [self.joints[n].index for n in model.arm_joints]
        self.fingers = [self.joints[n].index for n in model.finger_joints]
        self.ee = self.links[model.ee_link]
        self.v_max = np.asarray(model.v_max) * velocity_scale
        self.a_max = np.asarray(model.a_max) * accel_scale
        self.motion: Trapezoid | None = None
        self.motion_start = 0.0
        self._holding = False  # the hold targets have been sent and nothing has changed since
        self.hold_q = np.asarray(model.ready, dtype=float)
        self.finger_target = model.finger_travel
        self.finger_speed = 0.1
        self.finger_force = 20.0
        for j in self.fingers:
            self.client.changeDynamics(self.body, j, lateralFriction=1.0, spinningFriction=0.001)
        if len(self.fingers) == 2:
            # Couple the fingers so they stay symmetric: two force-limited position motors squeezing an object
            # are otherwise in neutral equilibrium and the pair drifts sideways (15 mm/s measured in a hold).
            gear = client.createConstraint(
                self.body, self.fingers[0], self.body, self.fingers[1], pb.JOINT_GEAR, [1, 0, 0], [0, 0, 0], [0, 0, 0]
            )
            client.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=100)

    def reset(self, q, opening: float | None = None) -> None:
        """Put the arm at joints q (rad) at rest, fingers at `opening` per finger (m, default fully open)."""
        q = np.asarray(q, dtype=float)
        for i, v in zip(self.arm, q, strict=True):
            self.client.resetJointState(self.body, i, float(v), 0.0)
        width = self.model.finger_travel if opening is None else opening
        for j in self.fingers:
            self.client.resetJointState(self.body, j, width, 0.0)
        self.hold_q, self.motion, self.finger_target = q.copy(), None, width
        self._holding = False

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
        """Execute `motion`, starting at sim time t_start (s); targets are streamed by command(t)."""
        self.motion, self.motion_start = motion, t_start
        self.hold_q = motion.q1.copy()
        self._holding = False

    def moving(self, t: float) -> bool:
        return self.motion is not None and t < self.motion_start + self.motion.duration

    def set_gripper(self, opening_per_finger: float, speed: float, force: float) -> None:
        """Drive each finger to `opening_per_finger` (m) at `speed` (m/s per finger) with `force` (N)."""
        self.finger_target = float(np.clip(opening_per_finger, 0.0, self.model.finger_travel))
        self.finger_speed, self.finger_force = speed, force
        self._holding = False

    def command(self, t: float) -> None:
        """Send this step's targets: the trajectory sample at t (s) or the hold pose, and the finger target."""
        if self.motion is not None:
            q, qd = self.motion.sample(t - self.motion_start)
            if t >= self.motion_start + self.motion.duration:
                self.motion = None
        elif self._holding:
            return  # PyBullet keeps motor targets: a hold already sent needs no resending every step
        else:
            q, qd = self.hold_q, np.zeros(len(self.arm))
            self._holding = True
        self.client.setJointMotorControlArray(
            self.body,
            self.arm,
            pb.POSITION_CONTROL,
            targetPositions=q.tolist(),
            targetVelocities=qd.tolist(),
            forces=list(self.model.arm_force),
            positionGains=[self.model.position_gain] * len(self.arm),
            velocityGains=[self.model.velocity_gain] * len(self.arm),
        )
        for j in self.fingers:
            self.client.setJointMotorControl2(
                self.body,
                j,
                pb.POSITION_CONTROL,
                targetPosition=self.finger_target,
                force=self.finger_force,
                maxVelocity=self.finger_speed,
            )
