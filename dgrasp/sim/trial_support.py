"""What a trial needs from the simulator side besides the World: the IK pool, the pre-grasp pose, the reach test."""

from __future__ import annotations

import numpy as np

from dgrasp.intercept import ComputeModel, InterceptPlanner, Reach
from dgrasp.sim import moves
from dgrasp.sim.arm import Arm, new_client
from dgrasp.sim.robots import robot_model
from dgrasp.sim.tracik import make_ik_solver
from dgrasp.spec import ExperimentSpec
from dgrasp.timing import TPoseTable


class TrialResources:
    """Built once per process and setting: IK solvers, the pre-grasp joints, the t_pose table, a planning arm.

    The planning arm is the robot in a kinematic client of its own; it only supplies joint limits and plans
    trajectories, so planning never touches a trial's world.
    """

    def __init__(self, spec: ExperimentSpec, table: TPoseTable):
        self.spec, self.table = spec, table
        self.model = robot_model(spec.robot, spec.arm.torso_height)
        self.pool = [
            make_ik_solver(spec.planner.ik_solver, self.model, tol=spec.arm.ik_tol)
            for _ in range(spec.planner.ik_solvers)
        ]
        self.ik = self.pool[0]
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
        self._next = 0

    def reach(self, xy: np.ndarray, yaw: float) -> Reach:
        """Plan the t_pose motion to (x, y) on the next solver of the pool."""
        solver = self.pool[self._next % len(self.pool)]
        self._next += 1
        timeout = self.spec.planner.ik_timeout if self.spec.planner.compute_time == "measured" else None
        plan = moves.plan_grasp(
            self.planning_arm, solver, self.q_pregrasp, xy, yaw, self.spec.arm.hover, self.z_grasp, timeout
        )
        return Reach(plan.ok, plan.duration if plan.ok else float("nan"), plan.reason, plan.ik_wall_s, plan)

    def compute_charge(self, ik_calls: int) -> float:
        """Sim time charged for `ik_calls` IK calls outside a planning pass (s; the model's cost)."""
        return self.spec.planner.ik_call_s * ik_calls

    def planner(self, spec: ExperimentSpec, t_gripper: float) -> InterceptPlanner:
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
            reach=self.reach,
            compute=ComputeModel(p.compute_time, p.plan_call_s, p.ik_call_s, p.ik_solvers),
            in_workspace=in_workspace,
            object_size=spec.object.size,
            opening=spec.gripper.max_opening,
            finger=self.model.finger_footprint,
        )
