"""Inverse kinematics on kinematic shadow clients, verified by forward kinematics, and charged to a trial's clock.

The simulated arm is never disturbed: every solver owns a DIRECT client with the robot loaded without shapes.
"""

from __future__ import annotations

import time

import numpy as np
import pybullet as pb

from dgrasp.planning.compute import Budget, ComputeLedger
from dgrasp.planning.plans import IKResult, timed_out_answer
from dgrasp.sim.arm import load_robot, new_client
from dgrasp.sim.robots import RobotModel, down_quaternion

# A re-call that shrinks a miss of more than STALL_FLOOR × tol by less than STALL_GAIN has stalled; after STALL_CALLS
# such calls in a row the target is out of reach. Measured: misses of 7-85 mm stay within 1 % from the third call
# on; a target at the edge of reach may creep to within tol by 1 % a call (0.14 -> 0.0999 mm in 14 calls), which is
# why misses under STALL_FLOOR × tol never count as stalled.
STALL_GAIN = 0.01
STALL_CALLS = 3
STALL_FLOOR = 10.0


class IKSolver:
    """Inverse kinematics on a kinematic shadow client of its own: the simulated arm is never disturbed.

    PyBullet's calculateInverseKinematics can miss by centimetres in one call; the solver re-calls it from its own
    answer until forward kinematics confirms the pose within `tol`, and reports a miss as unreachable: after
    `max_iterations` calls, or once the calls have stalled (STALL_CALLS in a row each shrinking a miss of over
    STALL_FLOOR × tol by less than STALL_GAIN).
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
        self._limits = {  # the null-space arguments of the first call, as PyBullet takes them
            "lowerLimits": self.lower.tolist(),
            "upperLimits": self.upper.tolist(),
            "jointRanges": (self.upper - self.lower).tolist(),
        }
        self._damping = [1e-3] * len(self.movable)
        self._zeros = [0.0] * len(self.movable)
        self.calls = 0  # solve() calls made: what the compute ledger must have charged
        self.jacobians = 0
        self.last_wall_s = 0.0

    def close(self) -> None:
        if self.client is not None:
            self.client.disconnect()
            self.client = None

    def set_arm(self, q: np.ndarray) -> None:
        """Put the kinematic arm at joints q (rad), at rest: one call for all joints."""
        self.client.resetJointStatesMultiDof(self.body, self.arm, [[v] for v in np.asarray(q, dtype=float).tolist()])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The grasp frame's geometric Jacobian at arm joints q: (6, dof), rows linear (m/rad) then angular (1),
        columns the arm joints, in the table frame."""
        start = time.perf_counter()
        self.set_arm(q)
        full = self.rest.copy()  # the fingers never move on this client: only the arm's joints are set
        full[self.arm_slots] = q
        zeros = self._zeros
        lin, ang = self.client.calculateJacobian(self.body, self.ee, [0.0, 0.0, 0.0], full.tolist(), zeros, zeros)
        self.jacobians += 1
        self.last_wall_s = time.perf_counter() - start
        return np.array([*lin, *ang])[:, self.arm_slots]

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
        (arm joints) is the start and the null-space rest pose. Each try stops after `max_iterations` calls, once
        they have stalled (see the class), or once `timeout` wall seconds have passed if given. A miss reports the
        error of its last call: for a stalled one, within about 1 % of what more calls would miss.
        """
        start = time.perf_counter()
        self.calls += 1
        seed = np.asarray(seed, dtype=float)
        yaws = (yaw, yaw + np.pi) if both_yaws else (yaw,)
        tries = [self._solve_one(position, y, seed, max_iterations, start, timeout, len(yaws)) for y in yaws]
        return best_answer(tries, seed, time.perf_counter() - start)

    def _solve_one(self, position, yaw, seed, max_iterations, start, timeout, tries) -> IKResult:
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
            **self._limits,
            restPoses=rest.tolist(),
            maxNumIterations=20,
            residualThreshold=1e-6,
        )
        q = np.asarray(sol)[self.arm_slots]
        pos_err = ang_err = np.inf
        iterations = stalled = 0
        while True:
            iterations += 1
            pos, orn = self.forward(q)
            before, pos_err = pos_err, float(np.linalg.norm(pos - target))
            ang_err = quaternion_angle(orn, quat)
            converged = pos_err < self.tol and ang_err < self.angle_tol
            stalled = stalled + 1 if STALL_FLOOR * self.tol < pos_err > (1 - STALL_GAIN) * before else 0
            out_of_time = timeout is not None and time.perf_counter() - start > timeout
            if converged or iterations >= max_iterations or out_of_time or stalled >= STALL_CALLS:
                break
            sol = self.client.calculateInverseKinematics(
                self.body,
                self.ee,
                target,
                quat,
                jointDamping=self._damping,
                maxNumIterations=50,
                residualThreshold=1e-7,
            )
            q = np.asarray(sol)[self.arm_slots]
        within = bool(np.all(q >= self.arm_lower) and np.all(q <= self.arm_upper))
        return IKResult(q, pos_err, ang_err, bool(converged and within), iterations, 0.0, yaw)


def best_answer(tries: list[IKResult], seed: np.ndarray, wall: float) -> IKResult:
    """Of the answers for several yaws, the successful one nearest `seed` (else the least wrong), with the effort
    of all of them."""
    ok = [r for r in tries if r.success]
    best = min(ok or tries, key=lambda r: np.abs(r.q - seed).max() if r.success else r.position_error)
    iterations = sum(r.iterations for r in tries)
    return IKResult(best.q, best.position_error, best.orientation_error, best.success, iterations, wall, best.yaw)


def quaternion_angle(a, b) -> float:
    """Angle between two orientations given as quaternions (rad)."""
    d = abs(float(np.dot(a, b))) / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(2 * np.arccos(min(1.0, d)))


class ChargedIK:
    """An IK solver whose every solve is charged to a trial's compute ledger, within an optional budget.

    The budget is a candidate's planner.ik_timeout: in model mode a solve whose modelled cost would exceed it is not
    made; in measured mode the solver is given the wall time left. A candidate that runs out is charged up to its
    budget (the solver ran until the timeout) and its answer says timed_out.
    """

    def __init__(self, solver: IKSolver, ledger: ComputeLedger, budget: Budget | None = None):
        self.solver, self.ledger, self.budget = solver, ledger, budget

    def solve(self, position, yaw: float, seed, max_iterations: int = 20, timeout=None, both_yaws=True) -> IKResult:
        budget = self.budget
        if budget is not None and not budget.allows_another():
            budget.time_out()
            return timed_out_answer(seed, yaw)
        measured = self.ledger.model.mode == "measured"
        limit = budget.remaining_s() if budget is not None and measured else None
        result = self.solver.solve(position, yaw, seed, max_iterations, timeout=limit, both_yaws=both_yaws)
        self.ledger.charge_solve(result.wall_s)
        if budget is not None and measured and not result.success and not budget.allows_another():
            budget.time_out()
            return timed_out_answer(seed, yaw)
        return result

    def jacobian(self, q) -> np.ndarray:
        """The grasp frame's Jacobian at q (see IKSolver.jacobian), charged as one Jacobian call."""
        J = self.solver.jacobian(np.asarray(q, dtype=float))
        self.ledger.charge_jacobian(self.solver.last_wall_s)
        return J

    def forward(self, q) -> tuple[np.ndarray, np.ndarray]:
        """The grasp frame's position (m) and quaternion at joints q by forward kinematics, charged like a Jacobian
        call."""
        start = time.perf_counter()
        pose = self.solver.forward(np.asarray(q, dtype=float))
        self.ledger.charge_jacobian(time.perf_counter() - start)
        return pose
