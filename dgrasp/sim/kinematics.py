"""The robot's own kinematics for a trial: IK on a kinematic client, moves planned from its answers, the pre-grasp
pose and the t_pose table, with every solve charged to the trial's compute ledger (the `Robot` of a controller).

`ArmResources` are built once per process and setting (the IK solver and a planning arm in kinematic clients of
their own, so planning never touches a trial's world); `Kinematics` binds them to one trial's ledger.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from dgrasp.planning.compute import Budget, ComputeLedger, ComputeModel
from dgrasp.planning.interception import Reach
from dgrasp.planning.otg import Limits
from dgrasp.planning.plans import PREGRASP_YAW, IKResult, MovePlan, grasp_height, grasp_solves
from dgrasp.sim import moves
from dgrasp.sim.arm import Arm, new_client
from dgrasp.sim.ik import ChargedIK
from dgrasp.sim.objects import pad_z
from dgrasp.sim.robots import robot_model
from dgrasp.sim.tracik import make_ik_solver


class ArmResources:
    """Per process and setting: the IK solver, a planning arm (joint limits, trajectories), the pre-grasp joints."""

    def __init__(self, spec):
        self.spec = spec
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
        self.q_pregrasp = pregrasp_joints(self.ik, spec, self.model)
        z = pad_z(spec)
        self.z_grasp = grasp_height(spec) if z is None else spec.scene.belt_height + z

    def compute_model(self) -> ComputeModel:
        p = self.spec.planner
        solves = grasp_solves(self.spec.arm.hover, self.z_grasp)
        return ComputeModel(p.compute_time, p.plan_call_s, p.ik_call_s, solves, p.jacobian_call_s, p.otg_call_s)

    def limits(self) -> Limits:
        """The arm's joint limits for online trajectories: positions from the URDF, the rest from the datasheet
        scaled by arm.velocity_scale and arm.acceleration_scale."""
        a = self.spec.arm
        return Limits(
            self.ik.arm_lower.copy(),
            self.ik.arm_upper.copy(),
            np.asarray(self.model.v_max) * a.velocity_scale,
            np.asarray(self.model.a_max) * a.acceleration_scale,
            np.asarray(self.model.j_max) * a.acceleration_scale,
        )


def pregrasp_joints(ik, spec, model) -> np.ndarray:
    """The arm joints of the pre-grasp pose: the grasp frame `arm.hover` above `arm.pregrasp`, pointing down.

    The IK answer nearest the robot's ready pose, with its wrist (the last arm joint) turned half a turn if that
    brings it nearer the middle of its range: the gripper is symmetric, so the grasp frame stays where it was. Following
    an object the wrist counter-turns the base joint, and from a pre-grasp beside the robot's axis the last joint would
    otherwise start near its limit."""
    px, py = spec.arm.pregrasp
    target = (px, py, spec.arm.hover)
    pre = ik.solve(target, PREGRASP_YAW, np.asarray(model.ready))
    if not pre.success:
        raise RuntimeError(f"the pre-grasp pose ({px}, {py}, {spec.arm.hover}) is unreachable for {spec.robot}")
    return centred_wrist(ik, pre.q, target)


def centred_wrist(ik, q: np.ndarray, target) -> np.ndarray:
    """q, or q with its last joint turned by π towards the middle of its range if that stays within the range, is
    nearer the middle and puts the grasp frame at `target` (m) still."""
    lo, hi = ik.arm_lower[-1], ik.arm_upper[-1]
    middle = (lo + hi) / 2
    turned = q.copy()
    turned[-1] -= np.copysign(np.pi, q[-1] - middle)
    if not lo <= turned[-1] <= hi or abs(turned[-1] - middle) >= abs(q[-1] - middle):
        return q
    position, _ = ik.forward(turned)
    return turned if float(np.linalg.norm(position - np.asarray(target))) < ik.tol else q


class Kinematics:
    """One trial's view of the robot's kinematics: every IK solve goes through the trial's ledger.

    `joint_positions` is the robot's proprioception (the measured joints of the simulated arm), given by the
    environment.
    """

    def __init__(
        self,
        res: ArmResources,
        table,  # the t_pose lookup (dgrasp.tpose.lookup): table(y) and table.at(points, yaws) (s)
        ledger: ComputeLedger,
        joint_positions: Callable[[], np.ndarray],
    ):
        self.res, self.t_pose, self.ledger, self.joint_positions = res, table, ledger, joint_positions
        self.q_pregrasp = res.q_pregrasp
        self.z_grasp = res.z_grasp
        self.grasp = None  # the object's grasp for this trial's gripper: the environment's to set (the World's)
        self.finger_footprint = res.model.finger_footprint
        self.fingertip_depth = res.model.fingertip_depth
        self.spec = res.spec
        self._ik = ChargedIK(res.ik, ledger)
        self.limits = res.limits()
        self.datasheet_v = np.asarray(res.model.v_max, dtype=float)
        self.datasheet_a = np.asarray(res.model.a_max, dtype=float)
        self.reference_accel = res.model.reference_accel * res.spec.arm.acceleration_scale
        self.meet_horizon = res.model.meet_horizon

    def solve(self, xyz, yaw: float, seed, both_yaws: bool = False) -> IKResult:
        """Arm joints that put the grasp frame at xyz (m) pointing down at yaw (rad), seeded at `seed`; charged."""
        return self._ik.solve(xyz, yaw, seed, both_yaws=both_yaws)

    def jacobian(self, q) -> np.ndarray:
        """The grasp frame's Jacobian (6, dof) at joints q; charged."""
        return self._ik.jacobian(q)

    def forward(self, q) -> tuple[np.ndarray, np.ndarray]:
        """The grasp frame's position (m) and quaternion (x, y, z, w) at joints q; charged."""
        return self._ik.forward(q)

    def reach(self, xy: np.ndarray, yaw: float, q_start=None) -> Reach:
        """Plan the t_pose motion to (x, y) for one candidate, charged, within planner.ik_timeout: from the
        pre-grasp pose, or from the joints `q_start` (a re-plan from where the arm is)."""
        spec, ledger = self.spec, self.ledger
        before = ledger.charged_s
        ik = ChargedIK(self.res.ik, ledger, Budget(ledger, spec.planner.ik_timeout))
        q0 = self.q_pregrasp if q_start is None else np.asarray(q_start, dtype=float)
        plan = moves.plan_grasp(self.res.planning_arm, ik, q0, xy, yaw, spec.arm.hover, self.z_grasp)
        duration = plan.duration if plan.ok else float("nan")
        return Reach(plan.ok, duration, plan.reason, plan.ik_wall_s, plan, ledger.charged_s - before, plan.ik_calls)

    def plan_transfer(self, q_start, xyz, yaw: float, both_yaws: bool = True) -> MovePlan:
        """A straight joint-space move to the grasp frame at xyz (m) pointing down at yaw (rad); charged."""
        return moves.plan_transfer(self.res.planning_arm, self._ik, q_start, xyz, yaw, both_yaws=both_yaws)

    def plan_vertical(self, q_start, xy, z_from: float, z_to: float, yaw: float) -> MovePlan:
        """A Cartesian-straight vertical move above (x, y) from z_from to z_to (m); charged."""
        return moves.plan_vertical(self.res.planning_arm, self._ik, q_start, xy, z_from, z_to, yaw)
