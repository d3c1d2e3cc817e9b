"""Arm moves built from verified IK: the transfer to a hover pose, Cartesian-straight vertical moves, and a grasp.

All heights are of the grasp frame above the table top (m); yaw is the grasp frame's x axis (rad), which the
fingers close across.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dgrasp.planning.plans import GraspPlan, MovePlan, grasp_height, vertical_waypoints
from dgrasp.planning.trapezoid import Trapezoid, gripper_close_time
from dgrasp.sim.arm import Arm
from dgrasp.sim.ik import IKSolver
from dgrasp.sim.world import World
from dgrasp.spec import ExperimentSpec


def plan_transfer(
    arm: Arm, ik: IKSolver, q_start, xyz, yaw: float, timeout: float | None = None, both_yaws: bool = True
) -> MovePlan:
    """A straight joint-space move from q_start to the grasp frame at xyz pointing down at yaw."""
    result = ik.solve(xyz, yaw, np.asarray(q_start, dtype=float), timeout=timeout, both_yaws=both_yaws)
    if result.timed_out:
        return MovePlan(None, (result,), "ik_timeout: the candidate's IK time budget ran out")
    if not result.success:
        return MovePlan(
            None,
            (result,),
            f"unreachable: IK misses {tuple(np.round(xyz, 3))} by {result.position_error * 1000:.1f} mm",
        )
    return MovePlan(arm.plan([q_start, result.q]), (result,))


def plan_vertical(arm: Arm, ik: IKSolver, q_start, xy, z_from: float, z_to: float, yaw: float) -> MovePlan:
    """A Cartesian-straight vertical move of the grasp frame from z_from to z_to above (x, y)."""
    n = vertical_waypoints(z_from, z_to)
    q = np.asarray(q_start, dtype=float)
    waypoints, answers = [q], []
    for z in np.linspace(z_from, z_to, n)[1:]:
        result = ik.solve((xy[0], xy[1], z), yaw, q, both_yaws=False)
        answers.append(result)
        if result.timed_out:
            return MovePlan(None, tuple(answers), "ik_timeout: the candidate's IK time budget ran out")
        if not result.success:
            return MovePlan(
                None, tuple(answers), f"unreachable: IK misses z = {z:.3f} m by {result.position_error * 1000:.1f} mm"
            )
        q = result.q
        waypoints.append(q)
    return MovePlan(arm.plan(waypoints), tuple(answers))


def plan_grasp(
    arm: Arm, ik: IKSolver, q_pregrasp, xy, yaw: float, hover: float, z_grasp: float, timeout: float | None = None
) -> GraspPlan:
    """The t_pose motion: from the pre-grasp joints to hover height above xy, then straight down to z_grasp."""
    transfer = plan_transfer(arm, ik, q_pregrasp, (xy[0], xy[1], hover), yaw, timeout)
    if not transfer.ok:
        return GraspPlan(transfer, MovePlan(None, (), ""), yaw, (xy[0], xy[1], z_grasp))
    chosen_yaw = transfer.ik[0].yaw
    descent = plan_vertical(arm, ik, transfer.end, xy, hover, z_grasp, chosen_yaw)
    return GraspPlan(transfer, descent, chosen_yaw, (xy[0], xy[1], z_grasp))


def execute(world: World, motion: Trapezoid, settle: float = 0.0, step=None) -> float:
    """Run a motion from now to its end (+ settle seconds), stepping with `step` (default world.step)."""
    start = world.t
    world.arm.follow(motion, start)
    world.run_until(start + motion.duration + settle, step or world.step)
    return start


def close_gripper(world: World, spec: ExperimentSpec) -> float:
    """Start closing the fingers at the spec's speed and force; returns t_gripper (s)."""
    world.arm.set_gripper(0.0, spec.gripper.velocity / 2, spec.gripper.force)
    return gripper_close_time(spec.gripper.max_opening, spec.object.size, spec.gripper.velocity)


def open_gripper(world: World, spec: ExperimentSpec) -> None:
    world.arm.set_gripper(spec.gripper.max_opening / 2, 1.0, spec.gripper.force)


def object_in_grasp_frame(world: World) -> np.ndarray:
    """The object's centre in the grasp frame (m): x along the approach-perpendicular, y the finger axis."""
    pos, quat = world.arm.ee_pose()
    rot = np.array(world.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
    return rot.T @ (world.object_state().position - pos)


def object_in_hand(world: World, spec: ExperimentSpec) -> bool:
    """Whether the object sits between the finger pads (within 1 cm sideways, 2 cm along the fingers)."""
    local = object_in_grasp_frame(world)
    grasp = world.grasp
    if getattr(grasp, "symmetric", True):  # the cube, or an object without a grasp
        hx = hy = hz = spec.object.size / 2
    else:
        (hx, hy), hz = grasp.half, grasp.height / 2
    return bool(abs(local[0]) < hx + 0.01 and abs(local[1]) < hy + 0.01 and abs(local[2]) < hz + 0.02)


def lift(world: World, ik: IKSolver, spec: ExperimentSpec, xy, yaw: float, z_grasp: float, step=None) -> MovePlan:
    """Plan the lift (straight up by spec.arm.lift_height from the arm's joints now) and run it at once: the static
    primitive; a trial's controller plans it through its charged kinematics instead."""
    plan = plan_vertical(world.arm, ik, world.arm.q(), xy, z_grasp, z_grasp + spec.arm.lift_height, yaw)
    if plan.ok:
        execute(world, plan.motion, step=step)
    return plan


def held(world: World, spec: ExperimentSpec) -> bool:
    """Success: the object is above the carrier by at least half the lift and between the fingers."""
    z = world.object_state().position[2] - world.surface_z - world.rest_z
    return bool(z >= spec.arm.lift_height / 2 and object_in_hand(world, spec))


@dataclass(frozen=True)
class GraspOutcome:
    success: bool
    reason: str
    slip: float  # object motion in the grasp frame during the hold (m)


def grasp_static(world: World, ik: IKSolver, spec: ExperimentSpec, q_pregrasp, xy, yaw: float, hold: float = 1.0):
    """The static grasp primitive: move above (x, y), descend, close, lift by lift_height, hold, judge."""
    z = grasp_height(spec)
    plan = plan_grasp(world.arm, ik, q_pregrasp, xy, yaw, spec.arm.hover, z)
    if not plan.ok:
        return GraspOutcome(False, plan.reason, float("nan"))
    open_gripper(world, spec)
    execute(world, plan.transfer.motion)
    execute(world, plan.descent.motion, settle=0.05)
    world.run_until(world.t + close_gripper(world, spec) + 0.1, world.step)
    if not object_in_hand(world, spec):
        return GraspOutcome(False, "missed", float("nan"))
    if not lift(world, ik, spec, xy, plan.yaw, z).ok:
        return GraspOutcome(False, "unreachable_lift", float("nan"))
    before = object_in_grasp_frame(world)
    world.run_until(world.t + hold, world.step)
    slip = float(np.linalg.norm(object_in_grasp_frame(world) - before))
    success = held(world, spec)
    return GraspOutcome(success, "" if success else "dropped", slip)
