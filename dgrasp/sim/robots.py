"""Robot descriptions: what dgrasp needs to know about an arm, resolved by name. Nothing outside sim/ sees these."""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

import pybullet_data

from dgrasp.planning.plans import down_quaternion  # noqa: F401  (re-exported: the grasp frame convention)
from dgrasp.sim import fetch_urdf
from dgrasp.spec.path_section import ROBOT_BASE_XY

ASSETS = Path(__file__).resolve().parent / "assets"


@dataclass(frozen=True)
class RobotModel:
    """An arm with a parallel gripper.

    Frames: `base_xyz` is the base in the table frame (m). The grasp frame (`ee_link`) points its z axis along the
    approach and the fingers close along its y axis (see down_quaternion). Limits are the real
    robot's: velocity (rad/s), acceleration (rad/s²) and jerk (rad/s³) per arm joint.
    """

    name: str
    urdf: str
    arm_joints: tuple[str, ...]
    finger_joints: tuple[str, ...]
    ee_link: str
    ready: tuple[float, ...]
    v_max: tuple[float, ...]
    a_max: tuple[float, ...]
    j_max: tuple[float, ...]
    arm_force: tuple[float, ...]
    finger_travel: float  # per finger, open (m)
    base_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    finger_footprint: tuple[float, float] = (0.03, 0.012)  # one finger seen from above: along, across (m)
    fingertip_depth: float = 0.0  # how far the fingertips reach below the grasp frame, pointing down (m)
    fixed_joints: tuple[tuple[str, float], ...] = ()
    position_gain: float = 0.3
    velocity_gain: float = 1.0
    perception: str = "collision"  # the arm's geometry in the perception camera's render (dgrasp/sim/perception.py)
    # The grasp frame's acceleration the tracking controller's reference asks of the arm (m/s²): its descent, lift
    # and brake after the grasp (times arm.acceleration_scale). At most what the joints' acceleration limits give
    # straight down over the belt, or the servo saturates, lags and overshoots the grasp height: tests/sim/test_fetch.py
    # measures the Fetch's; the Panda's 3 m/s² is above its 2.0 m/s² at the belt's centre (docs/track.md).
    reference_accel: float = 3.0
    meet_horizon: float = 2.0  # the latest meeting time the tracking controller tries, after its decision (s)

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
    j_max=(7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0),
    arm_force=(87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0),
    finger_travel=0.04,
    finger_footprint=(0.029, 0.034),  # measured: the finger's collision hull, 2.9 cm along, 3.4 cm thick
    fingertip_depth=0.0112,  # measured: the fingers' collision hulls end 11.2 mm below panda_grasptarget
    # Closer to the belt than the pre-grasp's 0.6 m: the Panda then reaches y = ±0.4 at the paper's 0.5 m hover.
    base_xyz=(*ROBOT_BASE_XY["panda"], 0.0),
)

FETCH_TABLE_HEIGHT = 0.38  # floor to table top (m) of the Fetch's placement; see docs/fetch.md

FETCH = RobotModel(
    name="fetch",
    # Written for dgrasp by dgrasp/sim/fetch_urdf.py from the Fetch arm's published kinematics, torso fixed at 0;
    # robot_model() swaps in a variant for another torso height.
    urdf="fetch.urdf",
    arm_joints=tuple(j.name for j in fetch_urdf.ARM_JOINTS),
    finger_joints=("r_gripper_finger_joint", "l_gripper_finger_joint"),
    ee_link="grasp",
    # A pre-grasp posture above (0.6, 0, 0.5) at torso 0, elbow out to the side, kept clear of the joint limits; the
    # IK seed of the pre-grasp solve.
    ready=(-0.866, -1.039, 1.827, 1.371, -0.539, 1.872, -0.747),
    # The URDF velocity limits (the arm's controllers); fetch_moveit_config caps some lower (docs/fetch.md).
    v_max=tuple(j.velocity for j in fetch_urdf.ARM_JOINTS),
    # fetch_moveit_config/config/joint_limits.yaml (Fetch Robotics' MoveIt configuration) max_acceleration.
    a_max=(1.5, 1.0, 1.5, 1.5, 1.5, 2.5, 2.5),
    # No jerk limits are published for the Fetch arm; 20 s⁻¹ times the acceleration limits (rise to full
    # acceleration in 50 ms) keeps its online trajectories smooth.
    j_max=tuple(20.0 * a for a in (1.5, 1.0, 1.5, 1.5, 1.5, 2.5, 2.5)),
    arm_force=tuple(j.effort for j in fetch_urdf.ARM_JOINTS),
    finger_travel=fetch_urdf.FINGER_TRAVEL,
    fingertip_depth=0.0175,  # measured: the fingers' collision hulls end 17.5 mm below the grasp frame
    # The base stands on the floor, FETCH_TABLE_HEIGHT below the table top, with the shoulder pan axis at x = 0.2026:
    # the belt at x = 0.6 is then reachable for y in [-0.4, 0.4] from the 0.5 m hover down to the grasp height over
    # the whole torso range.
    base_xyz=(*ROBOT_BASE_XY["fetch"], -FETCH_TABLE_HEIGHT),
    perception="visual",  # primitives, as cheap as its collision shapes, which leave out the base and torso
    # Its joints (MoveIt's limits, 5-15x below the Panda's) move the grasp frame straight down over the belt at
    # 0.44-0.80 m/s² at most; the Panda's 3 m/s² made it press the cube 1 cm into the belt and drop it.
    reference_accel=0.4,
    meet_horizon=3.0,  # its approaches from the pre-grasp take 1.9-2.2 s: within 2 s, times 1 + meet_slack, none fit
)

ROBOTS = {"panda": PANDA, "fetch": FETCH}


def robot_model(name: str, torso_height: float = 0.0) -> RobotModel:
    """The RobotModel for a spec's `robot` key; `torso_height` (m) is the Fetch's fixed torso lift."""
    try:
        model = ROBOTS[name]
    except KeyError:
        raise ValueError(f"robot {name!r} is not available; available: {', '.join(ROBOTS)}") from None
    if name == "fetch" and torso_height != 0.0:
        model = replace(model, urdf=str(fetch_variant(torso_height)))
    return model


def fetch_variant(torso_height: float) -> Path:
    """The Fetch URDF with the torso fixed at `torso_height` (m), generated once into dgrasp's cache folder
    ($DGRASP_CACHE, else ~/.cache/dgrasp, as for t_pose tables; the temporary folder if neither is writable)."""
    text = fetch_urdf.fetch_urdf(torso_height)
    name = f"fetch_torso_{torso_height:.6f}.urdf"
    root = os.environ.get("DGRASP_CACHE")
    folders = [Path(root) if root else Path.home() / ".cache" / "dgrasp", Path(tempfile.gettempdir()) / "dgrasp"]
    for folder in folders:
        path = folder / "urdf" / name
        try:
            if not (path.exists() and path.read_text() == text):
                fetch_urdf.write(path, torso_height)
            return path
        except OSError:
            continue
    raise OSError(f"cannot write the Fetch URDF for torso_height {torso_height} to any of {folders}")
