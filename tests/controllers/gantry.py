"""A fake robot for driving controllers without PyBullet: a gantry whose joints are the grasp frame's (x, y, z,
yaw) itself, so its IK is the identity and its moves are joint-space trapezoids (dgrasp.planning.trapezoid) at
fixed limits. Every solve is charged to the trial's ComputeLedger at the modelled cost, as the real robot's are.

`drive` plays the environment: the object moves along a straight line at constant speed, the observer samples it at
60 Hz, trajectories run by the sim clock, and the controller's decisions are collected. It is a test double of the
seam (dgrasp.controllers.base.Robot and the StepResult protocol), not a simulation of an arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dgrasp.controllers.interface import FollowTrajectory, GraspVelocity, Observation, StepResult
from dgrasp.planning.compute import ComputeLedger, ComputeModel
from dgrasp.planning.grasp import Grasp, Ungraspable
from dgrasp.planning.interception import Reach
from dgrasp.planning.otg import Limits
from dgrasp.planning.plans import GraspPlan, IKResult, MovePlan
from dgrasp.planning.trapezoid import Trapezoid

V_MAX = (1.0, 1.0, 1.0, 3.0)  # m/s, m/s, m/s, rad/s
A_MAX = (4.0, 4.0, 4.0, 12.0)
J_MAX = (40.0, 40.0, 40.0, 120.0)
LOWER, UPPER = (-0.2, -1.0, 0.0, -4 * math.pi), (1.2, 1.0, 0.8, 4 * math.pi)
# the grasp frame's twist (vx, vy, vz, wx, wy, wz) from joint rates: the gantry cannot tilt its hand
JACOBIAN = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1]], dtype=float)
IK_CALL_S = 0.002  # s charged per solve
PHYSICS_HZ = 240
OBSERVER_HZ = 60
CUBE = Grasp(angle=0.0, width=0.05, z=0.025, height=0.05, half=(0.025, 0.025), symmetric=True)


def bang_time(distance, v_max: float, a_max: float) -> np.ndarray:
    """The time of a rest-to-rest move over `distance` at the limits (s): a triangle, or a trapezoid."""
    d = np.abs(np.asarray(distance, dtype=float))
    return np.where(d < v_max**2 / a_max, 2 * np.sqrt(d / a_max), d / v_max + v_max / a_max)


class TPose:
    """The gantry's move time from the pre-grasp pose to a grasp at (x, y) (s): the slowest axis of the transfer,
    yaw included, then the descent; what a t_pose table would hold for it."""

    def __init__(self, gantry: Gantry):
        self.gantry = gantry

    def __call__(self, ys) -> np.ndarray:
        ys = np.atleast_1d(np.asarray(ys, dtype=float))
        return self.at(np.stack([np.full_like(ys, self.gantry.q_pregrasp[0]), ys], axis=1), np.zeros_like(ys))

    def at(self, points, yaws) -> np.ndarray:
        points, q0 = np.asarray(points, dtype=float), self.gantry.q_pregrasp
        axes = [bang_time(points[:, i] - q0[i], V_MAX[i], A_MAX[i]) for i in (0, 1)]
        axes.append(bang_time(np.asarray(yaws, dtype=float) - q0[3], V_MAX[3], A_MAX[3]))
        descent = bang_time(self.gantry.hover - self.gantry.z_grasp, V_MAX[2], A_MAX[2])
        return np.max(axes, axis=0) + descent


@dataclass
class Gantry:
    """The Robot protocol of dgrasp.controllers.base, for joints q = (x, y, z, yaw) (m, rad)."""

    q_pregrasp: np.ndarray = field(default_factory=lambda: np.array([0.6, 0.0, 0.25, -math.pi / 2]))
    z_grasp: float = 0.025
    hover: float = 0.25
    grasp: Grasp | Ungraspable = CUBE
    finger_footprint: tuple[float, float] = (0.02, 0.01)
    fingertip_depth: float = 0.01
    reference_accel: float = 4.0
    meet_horizon: float = 3.0
    reachable: bool = True  # False: every IK answer fails
    lift_reachable: bool = True  # False: the lift's IK fails
    ledger: ComputeLedger = field(default_factory=lambda: ComputeLedger(ComputeModel("model", 0.001, IK_CALL_S)))

    def __post_init__(self):
        self.t_pose = TPose(self)
        self.q = self.q_pregrasp.copy()
        self.limits = Limits(*(np.array(v, dtype=float) for v in (LOWER, UPPER, V_MAX, A_MAX, J_MAX)))

    def solve(self, xyz, yaw: float, seed, both_yaws: bool = False) -> IKResult:
        """The identity: the joints are the pose; with `both_yaws` the yaw nearer the seed's (yaw or yaw + π)."""
        self.ledger.charge_solve(0.0)
        if not self.reachable:
            return IKResult(np.asarray(seed, dtype=float), 1.0, 0.0, False, 1, 0.0, yaw)
        if both_yaws and abs(math.remainder(yaw + math.pi - seed[3], 2 * math.pi)) < abs(
            math.remainder(yaw - seed[3], 2 * math.pi)
        ):
            yaw = yaw + math.pi
        yaw = seed[3] + math.remainder(yaw - seed[3], 2 * math.pi)  # no joint wraps a whole turn
        return IKResult(np.array([*xyz, yaw], dtype=float), 0.0, 0.0, True, 1, 0.0, yaw)

    def jacobian(self, q) -> np.ndarray:
        self.ledger.charge_jacobian(0.0)
        return JACOBIAN.copy()

    def forward(self, q) -> tuple[np.ndarray, np.ndarray]:
        """The grasp frame's position (m) and its quaternion (x, y, z, w): pointing down, its x axis at q's yaw."""
        self.ledger.charge_jacobian(0.0)
        yaw = float(q[3])
        return np.asarray(q[:3], dtype=float), np.array([math.cos(yaw / 2), math.sin(yaw / 2), 0.0, 0.0])

    def _move(self, q0, q1) -> Trapezoid:
        return Trapezoid.plan([np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)], V_MAX, A_MAX)

    def grasp_plan(self, xy, yaw: float, q_start=None) -> GraspPlan:
        q0 = self.q_pregrasp if q_start is None else np.asarray(q_start, dtype=float)
        above, down = np.array([*xy, self.hover, yaw]), np.array([*xy, self.z_grasp, yaw])
        transfer, descent = MovePlan(self._move(q0, above), ()), MovePlan(self._move(above, down), ())
        return GraspPlan(transfer, descent, yaw, (float(xy[0]), float(xy[1]), self.z_grasp))

    def reach(self, xy, yaw: float, q_start=None) -> Reach:
        cost = self.ledger.charge_solve(0.0) + self.ledger.charge_solve(0.0)  # the hover pose, then the grasp
        if not self.reachable:
            return Reach(False, math.nan, "no IK solution", 0.0, None, cost, 2)
        plan = self.grasp_plan(xy, yaw, q_start)
        return Reach(True, plan.duration, "", 0.0, plan, cost, 2)

    def plan_transfer(self, q_start, xyz, yaw: float, both_yaws: bool = True) -> MovePlan:
        self.ledger.charge_solve(0.0)
        return MovePlan(self._move(q_start, [*xyz, yaw]), ())

    def plan_vertical(self, q_start, xy, z_from: float, z_to: float, yaw: float) -> MovePlan:
        self.ledger.charge_solve(0.0)
        if not self.lift_reachable and z_to > z_from:
            return MovePlan(None, (), "no IK solution")
        return MovePlan(self._move(q_start, [*xy, z_to, yaw]), ())

    def joint_positions(self) -> np.ndarray:
        return self.q.copy()


@dataclass
class Drive:
    """What happened when a controller was driven: phases in the order first entered, decisions, the outcome."""

    phases: list = field(default_factory=list)
    decisions: list = field(default_factory=list)
    decided_at: list = field(default_factory=list)  # the sim time of each decision (s)
    commands: list = field(default_factory=list)
    t_end: float = math.nan


def drive(
    controller,
    robot: Gantry,
    speed: float = 0.1,
    x: float = 0.6,
    y0: float = 0.4,
    seen: bool = True,
    max_s: float = 12.0,
) -> Drive:
    """Run `controller` against `robot` while the object moves along x at y0 − speed·t (m), observed at 60 Hz."""
    out = Drive()
    trajectory: FollowTrajectory | None = None
    velocity: GraspVelocity | None = None
    step_s, every = 1.0 / PHYSICS_HZ, PHYSICS_HZ // OBSERVER_HZ
    t, n = 0.0, 0

    def report(decision) -> None:
        out.decisions.append(decision)
        out.decided_at.append(t)

    controller.report = report

    def result() -> StepResult:
        observations = ()
        if seen and n % every == 0:
            observations = (Observation(t, x, y0 - speed * t, t),)
        moving = trajectory is not None and t < (trajectory.start or 0.0) + trajectory.motion.duration
        return StepResult(t, observations, 0, moving)

    commands = controller.reset(robot, result())  # as the trial does: reset decides on the first step
    while controller.outcome is None and t < max_s:
        for c in commands or ():
            out.commands.append(c)
            if isinstance(c, FollowTrajectory):
                trajectory, velocity = (c if c.start is not None else FollowTrajectory(c.motion, t)), None
            elif isinstance(c, GraspVelocity):
                trajectory, velocity = None, c
        if velocity is not None:  # the Cartesian velocity layer: the gantry's joints are the frame
            robot.q = robot.q + step_s * np.array([*velocity.linear, velocity.yaw_rate])
        elif trajectory is not None and t >= trajectory.start:
            elapsed = t - trajectory.start
            if isinstance(trajectory.motion, Trapezoid):
                elapsed = min(elapsed, trajectory.motion.duration)
            robot.q = np.asarray(trajectory.motion.sample(elapsed)[0], dtype=float)
        if not out.phases or out.phases[-1] != controller.phase:
            out.phases.append(controller.phase)
        n += 1
        t = n * step_s
        step = result()
        controller.observe(step)
        commands = controller.act(step)
    out.t_end = t
    return out
