"""What a trial needs from the simulator side besides the World: IK charged to the sim clock, the pre-grasp pose,
the planning arm and the interception planner wired to them."""

from __future__ import annotations

import numpy as np

from dgrasp.compute import Budget, ComputeLedger, ComputeModel
from dgrasp.intercept import InterceptPlanner, Reach
from dgrasp.sim import moves
from dgrasp.sim.arm import Arm, IKResult, IKSolver, new_client, timed_out_answer
from dgrasp.sim.robots import robot_model
from dgrasp.sim.tracik import make_ik_solver
from dgrasp.spec import ExperimentSpec
from dgrasp.timing import TPoseTable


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


class TrialResources:
    """Built once per process and setting: the IK solver, the pre-grasp joints, the t_pose table, a planning arm.

    The planning arm is the robot in a kinematic client of its own; it only supplies joint limits and plans
    trajectories, so planning never touches a trial's world. Solves made here before any trial (the pre-grasp
    pose) are not charged: the world is not running yet.
    """

    def __init__(self, spec: ExperimentSpec, table: TPoseTable):
        self.spec, self.table = spec, table
        self.model = robot_model(spec.robot, spec.arm.torso_height)
        self.ik = make_ik_solver(spec.planner.ik_solver, self.model, tol=spec.arm.ik_tol)
        self._client = new_client()
        self.planning_arm = Arm(
            self._client,
            self.model,
            spec.arm.velocity_scale,
            spec.arm.acceleration_scale,
            visual=False,
            collision=False,
        )
        px, py = spec.arm.pregrasp
        pre = self.ik.solve((px, py, spec.arm.hover), -np.pi / 2, np.asarray(self.model.ready))
        if not pre.success:
            raise RuntimeError(f"the pre-grasp pose ({px}, {py}, {spec.arm.hover}) is unreachable for {spec.robot}")
        self.q_pregrasp = pre.q
        self.z_grasp = moves.grasp_height(spec)

    def compute_model(self) -> ComputeModel:
        p = self.spec.planner
        solves = moves.grasp_solves(self.spec.arm.hover, self.z_grasp)
        return ComputeModel(p.compute_time, p.plan_call_s, p.ik_call_s, solves)

    def charged_ik(self, ledger: ComputeLedger) -> ChargedIK:
        """The IK of a trial outside candidate planning (refinement, lift): charged, without a budget."""
        return ChargedIK(self.ik, ledger)

    def reach_solver(self, ledger: ComputeLedger):
        """Plan the t_pose motion to (x, y) for one candidate, charged, within planner.ik_timeout."""

        def reach(xy: np.ndarray, yaw: float) -> Reach:
            before = ledger.charged_s
            ik = ChargedIK(self.ik, ledger, Budget(ledger, self.spec.planner.ik_timeout))
            plan = moves.plan_grasp(self.planning_arm, ik, self.q_pregrasp, xy, yaw, self.spec.arm.hover, self.z_grasp)
            duration = plan.duration if plan.ok else float("nan")
            return Reach(plan.ok, duration, plan.reason, plan.ik_wall_s, plan, ledger.charged_s - before, plan.ik_calls)

        return reach

    def planner(self, spec: ExperimentSpec, t_gripper: float, ledger: ComputeLedger) -> InterceptPlanner:
        p = spec.planner
        (x0, x1), (y0, y1) = spec.scene.table_x, spec.scene.table_y
        margin = spec.object.size

        def in_workspace(points: np.ndarray) -> np.ndarray:
            x, y = points[:, 0], points[:, 1]
            return (x > x0 + margin) & (x < x1 - margin) & (y > y0 + margin) & (y < y1 - margin)

        return InterceptPlanner(
            t_pose=self.table,
            t_gripper=t_gripper,
            horizon=p.horizon,
            dt=p.dt,
            k=p.k,
            spacing=p.spacing,
            margin=p.margin,
            reach=self.reach_solver(ledger),
            compute=ledger,
            in_workspace=in_workspace,
            object_size=spec.object.size,
            opening=spec.gripper.max_opening,
            finger=self.model.finger_footprint,
        )
