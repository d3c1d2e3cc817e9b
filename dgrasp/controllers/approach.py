"""Online trajectories to a moving grasp-frame target, for the approach (pure, through the robot's charged
kinematics).

Each tick: IK of the target pose (seeded at the previous answer, so the arm never flips), the target joint velocity
that moves no joint nearer its limit than needed (dgrasp.planning.rates), and a jerk-limited trajectory
(dgrasp.planning.otg) from the state the current trajectory commands when the new one takes effect. Every solve,
Jacobian and trajectory is charged; the new trajectory starts after that compute.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dgrasp.controllers.grasp_frame import Target
from dgrasp.planning import otg
from dgrasp.planning.otg import JointState
from dgrasp.planning.rates import least_peak_velocity, limited, peak_ratio

DAMPING = 0.01  # damped least squares: J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹, λ in m (and rad)
VELOCITY_MARGIN = 0.95  # target joint velocities are scaled down to at most this fraction of the limits


@dataclass(frozen=True)
class Tick:
    """One servo step's result: the trajectory and when it starts (s), or why there is none (`error`: the
    trajectory library failed on the input, rather than the motion being infeasible)."""

    trajectory: otg.OnlineTrajectory | None
    start: float
    goal_q: np.ndarray | None = None
    reason: str = ""
    error: bool = False


class Servo:
    """The arm's commanded trajectory and the re-planning that keeps it on a moving target."""

    def __init__(self, robot, q_rest: np.ndarray):
        self.robot = robot
        self.limits = robot.limits
        self.trajectory: otg.OnlineTrajectory | None = None
        self.start = 0.0
        self.rest = np.asarray(q_rest, dtype=float)
        self.goal_q: np.ndarray | None = None
        self.goal_yaw = 0.0
        self.goal_ratio = 0.0

    def tick_cost(self) -> float:
        """The modelled compute of one tick (s): one IK solve, one Jacobian and one trajectory."""
        m = self.robot.ledger.model
        return m.ik_call_s + m.jacobian_call_s + m.otg_call_s

    def state(self, t: float) -> JointState:
        """What the arm is commanded to be at trial time t (at rest before the first trajectory)."""
        if self.trajectory is None:
            return JointState.at_rest(self.rest)
        return self.trajectory.state(t - self.start)

    def goal(self, target: Target, seed=None) -> tuple[np.ndarray | None, np.ndarray | None, str]:
        """Joint positions and velocities of the grasp frame at `target` (charged), or (None, None, why). The
        gripper is symmetric: yaw + π is tried too, and the answer nearest the seed kept (`goal_yaw` says which)."""
        seed = self.goal_q if seed is None and self.goal_q is not None else (self.rest if seed is None else seed)
        answer = self.robot.solve(target.xyz, target.yaw, seed, both_yaws=True)
        if not answer.success:
            miss = f"{answer.position_error * 1000:.1f} mm"
            return None, None, f"unreachable: IK misses {np.round(target.xyz, 3).tolist()} by {miss}"
        self.goal_yaw = float(answer.yaw)
        J = self.robot.jacobian(answer.q)
        twist = np.array([*target.velocity, 0.0, 0.0, target.yaw_rate])
        qd = least_peak_velocity(J, twist, self.limits.v_max)
        self.goal_ratio = peak_ratio(qd, self.limits.v_max)  # > 1: the arm cannot follow the target there
        return answer.q, limited(qd, self.limits.v_max, VELOCITY_MARGIN), ""

    def plan(self, t: float, target: Target, t_goal: float, seed=None) -> Tick:
        """Re-plan at trial time t to reach `target` at t_goal (s, or as soon as the limits allow after it)."""
        ledger = self.robot.ledger
        before = ledger.charged_s
        start = t + self.tick_cost()
        now = self.state(start)
        q, qd, why = self.goal(target, seed)
        if q is None:
            return Tick(None, start, None, why)
        result = otg.plan(now, JointState(q, qd, np.zeros_like(q)), self.limits, max(0.0, t_goal - start))
        ledger.charge_otg(result.wall_s)
        start = max(start, t + ledger.charged_s - before)
        if not result.ok:
            return Tick(None, start, q, result.reason, result.error)
        return Tick(result.trajectory, start, q)

    def commit(self, tick: Tick) -> None:
        self.trajectory, self.start, self.goal_q = tick.trajectory, tick.start, tick.goal_q

    def time_to(self, target: Target, seed=None) -> tuple[float, Tick | None, str]:
        """How long (s) the arm needs from rest at `rest` to `target` (a trial plan, charged), and that plan."""
        q, qd, why = self.goal(target, seed if seed is not None else self.rest)
        if q is None:
            return np.inf, None, why
        result = otg.plan(JointState.at_rest(self.rest), JointState(q, qd, np.zeros_like(q)), self.limits)
        self.robot.ledger.charge_otg(result.wall_s)
        if not result.ok:
            return np.inf, None, result.reason
        return result.trajectory.duration, Tick(result.trajectory, 0.0, q), ""
