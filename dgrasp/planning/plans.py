"""Records of planned arm motion, pure data: IK answers, moves built from them, and the grasp plan of a candidate.

Heights are of the grasp frame above the table top (m); yaw is the grasp frame's x axis (rad), which the fingers
close across. The simulator side (dgrasp/sim/moves.py) builds these; controllers only read them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dgrasp.planning.trapezoid import Trapezoid

VERTICAL_STEP = 0.04  # spacing of IK waypoints along a vertical move (m); keeps it straight within ~2 mm
PREGRASP_YAW = -np.pi / 2  # grasp-frame yaw of the pre-grasp pose and the t_pose sweep: fingers across a y belt


@dataclass(frozen=True)
class IKResult:
    """The answer of one IK solve: `q` the arm joints (rad), `position_error` (m) and `orientation_error` (rad) of
    that answer by forward kinematics, `success` whether both are within tolerance, and the effort spent;
    `timed_out` when the solve was not made because the candidate's IK time budget had run out."""

    q: np.ndarray
    position_error: float
    orientation_error: float
    success: bool
    iterations: int
    wall_s: float
    yaw: float = 0.0
    timed_out: bool = False


def timed_out_answer(seed, yaw: float) -> IKResult:
    """The answer of a solve that was not made because the candidate's IK time budget ran out."""
    return IKResult(np.asarray(seed, dtype=float), np.inf, np.inf, False, 0, 0.0, yaw, timed_out=True)


@dataclass(frozen=True)
class MovePlan:
    """A planned move: the trajectory (None when unreachable), the IK answers behind it, and why it failed."""

    motion: Trapezoid | None
    ik: tuple[IKResult, ...]
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.motion is not None

    @property
    def duration(self) -> float:
        return self.motion.duration if self.motion is not None else float("nan")

    @property
    def ik_wall_s(self) -> float:
        return float(sum(r.wall_s for r in self.ik))

    @property
    def end(self) -> np.ndarray:
        return self.motion.q1 if self.motion is not None else self.ik[-1].q


@dataclass(frozen=True)
class GraspPlan:
    """Pre-grasp → hover above (x, y) → straight down to the grasp height: the two moves of t_pose."""

    transfer: MovePlan
    descent: MovePlan
    yaw: float
    target: tuple[float, float, float]

    @property
    def ok(self) -> bool:
        return self.transfer.ok and self.descent.ok

    @property
    def duration(self) -> float:
        """The planned t_pose (s): transfer plus descent."""
        return self.transfer.duration + self.descent.duration

    @property
    def reason(self) -> str:
        return self.transfer.reason or self.descent.reason

    @property
    def ik_calls(self) -> int:
        """IK solves made (a solve refused for the budget is not one)."""
        return sum(not r.timed_out for r in (*self.transfer.ik, *self.descent.ik))

    @property
    def ik_wall_s(self) -> float:
        return self.transfer.ik_wall_s + self.descent.ik_wall_s

    @property
    def joint_distance(self) -> float:
        return sum(m.motion.joint_distance() for m in (self.transfer, self.descent) if m.motion is not None)


def vertical_waypoints(z_from: float, z_to: float) -> int:
    """Waypoints of a vertical move, the start included: each after the start costs one IK solve."""
    return max(2, int(np.ceil(abs(z_to - z_from) / VERTICAL_STEP)) + 1)


def grasp_solves(hover: float, z_grasp: float) -> int:
    """IK solves of one candidate grasp plan: the transfer to the hover pose, then one per descent waypoint."""
    return 1 + vertical_waypoints(hover, z_grasp) - 1


def grasp_height(spec) -> float:
    """Grasp-frame height at which the finger pads are centred on the cube (m above the table)."""
    return spec.scene.belt_height + spec.object.size / 2


def down_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """Orientation (x, y, z, w) of a grasp frame pointing straight down with its x axis at `yaw` (rad)."""
    # R = Rz(yaw)·Rx(π): z axis -> −z, x axis -> (cos yaw, sin yaw, 0)
    c, s = np.cos(yaw / 2), np.sin(yaw / 2)
    return (float(c), float(s), 0.0, 0.0)


def rotation_error(current, desired) -> np.ndarray:
    """The rotation (rad, axis × angle, table frame) that takes orientation `current` to `desired` (quaternions
    x, y, z, w): e = 2·sign(w)·vec(desired ⊗ current⁻¹)."""
    x1, y1, z1, w1 = (float(v) for v in desired)
    x0, y0, z0, w0 = -float(current[0]), -float(current[1]), -float(current[2]), float(current[3])  # inverse
    w = w1 * w0 - x1 * x0 - y1 * y0 - z1 * z0
    vec = np.array(
        [
            w1 * x0 + x1 * w0 + y1 * z0 - z1 * y0,
            w1 * y0 - x1 * z0 + y1 * w0 + z1 * x0,
            w1 * z0 + x1 * y0 - y1 * x0 + z1 * w0,
        ]
    )
    return 2.0 * (1.0 if w >= 0 else -1.0) * vec
