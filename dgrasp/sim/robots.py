"""Robot descriptions: what dgrasp needs to know about an arm, resolved by name. Nothing outside sim/ sees these."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet_data

ASSETS = Path(__file__).resolve().parent / "assets"


@dataclass(frozen=True)
class RobotModel:
    """An arm with a parallel gripper.

    Frames: `base_xyz` is the base in the table frame (m). The grasp frame (`ee_link`) points its z axis along the
    approach; `finger_axis` is the axis of the grasp frame along which the fingers close. Limits are the real
    robot's: velocity (rad/s) and acceleration (rad/s²) per arm joint.
    """

    name: str
    urdf: str
    arm_joints: tuple[str, ...]
    finger_joints: tuple[str, ...]
    ee_link: str
    ready: tuple[float, ...]
    v_max: tuple[float, ...]
    a_max: tuple[float, ...]
    arm_force: tuple[float, ...]
    finger_travel: float  # per finger, open (m)
    base_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    finger_axis: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fixed_joints: tuple[tuple[str, float], ...] = ()
    position_gain: float = 0.3
    velocity_gain: float = 1.0

    @property
    def urdf_path(self) -> str:
        path = ASSETS / self.urdf
        return str(path) if path.exists() else str(Path(pybullet_data.getDataPath()) / self.urdf)

    @property
    def dof(self) -> int:
        return len(self.arm_joints)


PANDA = RobotModel(
    name="panda",
    urdf="franka_panda/panda.urdf",
    arm_joints=tuple(f"panda_joint{i}" for i in range(1, 8)),
    finger_joints=("panda_finger_joint1", "panda_finger_joint2"),
    ee_link="panda_grasptarget",
    ready=(0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
    # Franka Emika Panda datasheet limits.
    v_max=(2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61),
    a_max=(15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),
    arm_force=(87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0),
    finger_travel=0.04,
    # Closer to the belt than the pre-grasp's 0.6 m: the Panda then reaches y = ±0.4 at the paper's 0.5 m hover.
    base_xyz=(0.2, 0.0, 0.0),
)

ROBOTS = {"panda": PANDA}


def robot_model(name: str, torso_height: float = 0.0) -> RobotModel:
    """The RobotModel for a spec's `robot` key."""
    try:
        model = ROBOTS[name]
    except KeyError:
        raise ValueError(f"robot {name!r} is not available; available: {', '.join(ROBOTS)}") from None
    return model


def down_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """Orientation (x, y, z, w) of a grasp frame pointing straight down with its x axis at `yaw` (rad)."""
    # R = Rz(yaw)·Rx(π): z axis -> −z, x axis -> (cos yaw, sin yaw, 0)
    c, s = np.cos(yaw / 2), np.sin(yaw / 2)
    return (float(c), float(s), 0.0, 0.0)
