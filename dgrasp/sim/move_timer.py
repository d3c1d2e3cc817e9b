"""Measuring one t_pose point in simulation: plan the grasp motion, run it, time it until the arm has settled."""

from __future__ import annotations

import functools

import numpy as np

from dgrasp.planning.plans import PREGRASP_YAW, grasp_height
from dgrasp.sim import moves
from dgrasp.sim.kinematics import pregrasp_joints
from dgrasp.sim.tracik import make_ik_solver
from dgrasp.sim.world import World
from dgrasp.spec import ExperimentSpec
from dgrasp.spec.base_section import BaseSpec

SETTLE_TOL = 5e-4  # grasp frame within this of the target (m) ...
SETTLE_SPEED = 0.02  # ... with every arm joint slower than this (rad/s), and staying so
SETTLE_WINDOW = 0.3  # how long after the planned end to keep watching (s)


class SweepContext:
    """A world with the arm at the pre-grasp pose on a fixed base, saved once and restored before every point.
    A t_pose table is the arm's, relative to its base: a moving base in the spec (base.velocity) is left out, as
    the table key leaves it out."""

    def __init__(self, spec: ExperimentSpec):
        spec = spec.model_copy(update={"base": BaseSpec()})
        self.spec = spec
        self.world = World(spec, with_object=False)
        self.ik = make_ik_solver(spec.planner.ik_solver, self.world.model, tol=spec.arm.ik_tol)
        self.yaw = PREGRASP_YAW
        self.z_grasp = grasp_height(spec)
        try:
            self.q_pregrasp = pregrasp_joints(self.ik, spec, self.world.model)
        except RuntimeError as exc:  # every point is then unreachable: a result, not a failed sweep
            self.unreachable = str(exc)
            return
        self.unreachable = ""
        self.world.arm.reset(self.q_pregrasp)
        self.world.run_until(self.world.t + 0.1)
        self.t0 = self.world.t
        self.state = self.world.save()

    def measure(self, iteration: int, y: float, x: float | None = None, yaw: float | None = None) -> dict:
        """One row of tpose.csv for the grasp at (x, y) (default x: the pre-grasp's) with the fingers across `yaw`
        (rad; default the sweep's)."""
        spec, world = self.spec, self.world
        if self.unreachable:
            row = {"iteration": iteration, "y": y, "ik_time_wall": 0.0, "ik_time_sim": 0.0, "ik_calls": 0}
            return {**row, "reachable": False, "reason": self.unreachable, **dict.fromkeys(MEASURED, float("nan"))}
        world.restore(self.state, self.t0)
        x = spec.arm.pregrasp[0] if x is None else x
        yaw = self.yaw if yaw is None else yaw
        plan = moves.plan_grasp(world.arm, self.ik, self.q_pregrasp, (x, y), yaw, spec.arm.hover, self.z_grasp)
        row = {
            "iteration": iteration,
            "y": y,
            "ik_time_wall": plan.ik_wall_s,
            "ik_time_sim": plan.ik_calls * spec.planner.ik_call_s,
            "ik_calls": plan.ik_calls,
            "reachable": plan.ok,
            "reason": plan.reason,
        }
        if not plan.ok:
            return {**row, **dict.fromkeys(MEASURED, float("nan"))}
        actual, err = self._run(plan)
        return {
            **row,
            "t_pose_estimate": plan.duration,
            "t_pose_actual": actual,
            "offset": actual - plan.duration,
            "t_transfer": plan.transfer.duration,
            "t_descent": plan.descent.duration,
            "joint_distance": plan.joint_distance,
            "final_error_mm": err * 1000,
            "reachable": bool(np.isfinite(actual)),
            "reason": "" if np.isfinite(actual) else "did not settle within the tolerance",
        }

    def _run(self, plan) -> tuple[float, float]:
        """Stream the transfer then the descent; the time until the grasp frame settles at the target (s, NaN if
        it never does within SETTLE_WINDOW after the planned end) and the final position error (m)."""
        world = self.world
        target = np.asarray(plan.target)
        start = world.t
        world.arm.follow(plan.transfer.motion, start)
        t_descent = start + plan.transfer.duration
        descending, settled_at = False, None
        end = start + plan.duration + SETTLE_WINDOW
        err = float("inf")
        while world.t < end - 1e-12:
            if not descending and world.t >= t_descent - 1e-9:
                world.arm.follow(plan.descent.motion, t_descent)
                descending = True
            world.step()
            pos, _ = world.arm.ee_pose()
            err = float(np.linalg.norm(pos - target))
            still = err < SETTLE_TOL and np.abs(world.arm.qd()).max() < SETTLE_SPEED and descending
            if still and settled_at is None:
                settled_at = world.t
            elif not still:
                settled_at = None
        actual = (settled_at - start) if settled_at is not None else float("nan")
        return actual, err

    def plan_yaws(self, x: float, y: float, yaws) -> list[float]:
        """The planned t_pose (s) of grasps at (x, y) across each of `yaws` (rad), without running them; NaN if
        unreachable. A point unreachable at the first yaw is not tried at the others (reach hardly depends on the
        yaw, and an unreachable point costs more IK calls than a reachable one)."""
        spec, arm = self.spec, self.world.arm
        if self.unreachable:
            return [float("nan")] * len(yaws)
        out: list[float] = []
        for yaw in yaws:
            plan = moves.plan_grasp(arm, self.ik, self.q_pregrasp, (x, y), yaw, spec.arm.hover, self.z_grasp)
            out.append(plan.duration if plan.ok else float("nan"))
            if not out[0] == out[0]:
                return [float("nan")] * len(yaws)
        return out


MEASURED = ("t_pose_estimate", "t_pose_actual", "offset", "t_transfer", "t_descent", "joint_distance", "final_error_mm")


@functools.lru_cache(maxsize=4)
def _context(spec_json: str) -> SweepContext:
    return SweepContext(ExperimentSpec.model_validate_json(spec_json))


def sweep_context(spec: ExperimentSpec) -> SweepContext:
    """This process's sweep context for `spec` (built once, reused for every point it measures)."""
    return _context(spec.model_dump_json())
