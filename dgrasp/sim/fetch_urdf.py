"""The Fetch arm description dgrasp ships, generated from the robot's published kinematics (no meshes, no copied URDF).

Kinematics (joint origins, axes, limits, velocities, efforts) are the public numbers of the Fetch Robotics arm; every
shape is a primitive (box, cylinder, capsule) sized to the real links, and every inertia is computed from its shape.
The prismatic torso is written as a fixed joint at a chosen lift, so PyBullet's IK and TRAC-IK see the 7 arm joints
only. Continuous joints (upperarm, forearm and wrist roll) get finite limits of ±2π (both IK solvers and the planner
need a finite range). A `grasp` frame sits between the finger pads with z along the approach and y along the finger
motion, the convention of `robots.down_quaternion`.

`python -m dgrasp.sim.fetch_urdf` rewrites the shipped assets/fetch.urdf (torso at 0).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

ASSET = Path(__file__).resolve().parent / "assets" / "fetch.urdf"

TORSO_ORIGIN = (-0.0869, 0.0, 0.3774)  # torso_lift_link from base_link at zero lift (m)
TORSO_TRAVEL = 0.38615  # prismatic torso lift range (m)
GRIPPER_OFFSET = 0.1664  # gripper_link from wrist_roll_link along x (m)
FINGER_Y = 0.0159  # finger joint origins at ±y in gripper_link (m)
FINGER_TRAVEL = 0.05  # per finger (m); pads touch at 0, so the pad gap is the sum of both fingers' travel
FINGER_VELOCITY = 0.05  # m/s
FINGER_EFFORT = 60.0  # N
CONTINUOUS_LIMIT = 2 * math.pi  # finite range given to the continuous roll joints (rad)

# The finger pads: centred on the grasp frame along the approach, short enough that the tips clear a belt 7.5 mm
# below the bottom of a 5 cm cube whose centre is at the grasp frame.
PAD_LENGTH = 0.035  # along the approach (m)
PAD_WIDTH = 0.03  # across the approach (m)
FINGER_THICKNESS = 0.012  # along the finger motion (m)
PALM_FACE = -0.03  # gripper body front face, x in gripper_link (m): 5 mm above the top of a 5 cm cube
GRASP_OFFSET = 0.0  # grasp frame along gripper_link x (m): the centre of the finger pads
FINGER_MASS = 0.08  # kg
PAD_FRICTION = 1.0
PAD_STIFFNESS = 30000.0  # contact stiffness (N/m) and damping of the pads
PAD_DAMPING = 1000.0


@dataclass(frozen=True)
class ArmJoint:
    name: str
    parent: str
    child: str
    origin: tuple[float, float, float]  # from the parent link (m)
    axis: tuple[float, float, float]
    lower: float  # rad
    upper: float  # rad
    velocity: float  # rad/s
    effort: float  # N·m
    continuous: bool = False


def _roll(name, parent, child, origin, velocity, effort):
    return ArmJoint(name, parent, child, origin, (1, 0, 0), -CONTINUOUS_LIMIT, CONTINUOUS_LIMIT, velocity, effort, True)


ARM_JOINTS = (
    ArmJoint(
        "shoulder_pan_joint", "torso_lift_link", "shoulder_pan_link", (0.1195, 0, 0.3486), (0, 0, 1), -1.6056, 1.6056,
        1.256, 33.82,
    ),
    ArmJoint(
        "shoulder_lift_joint", "shoulder_pan_link", "shoulder_lift_link", (0.117, 0, 0.06), (0, 1, 0), -1.221, 1.518,
        1.454, 131.76,
    ),
    _roll("upperarm_roll_joint", "shoulder_lift_link", "upperarm_roll_link", (0.219, 0, 0), 1.571, 76.94),
    ArmJoint(
        "elbow_flex_joint", "upperarm_roll_link", "elbow_flex_link", (0.133, 0, 0), (0, 1, 0), -2.251, 2.251, 1.521,
        66.18,
    ),
    _roll("forearm_roll_joint", "elbow_flex_link", "forearm_roll_link", (0.197, 0, 0), 1.571, 29.35),
    ArmJoint(
        "wrist_flex_joint", "forearm_roll_link", "wrist_flex_link", (0.1245, 0, 0), (0, 1, 0), -2.16, 2.16, 2.268,
        25.70,
    ),
    _roll("wrist_roll_joint", "wrist_flex_link", "wrist_roll_link", (0.1385, 0, 0), 2.268, 7.36),
)  # fmt: skip


@dataclass(frozen=True)
class Shape:
    """A primitive in its link's frame: kind box (size = x, y, z), cylinder or capsule (size = radius, length, along
    the axis `along`), centred at `xyz`."""

    kind: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    along: str = "z"

    def rpy(self) -> tuple[float, float, float]:
        return {"x": (0.0, math.pi / 2, 0.0), "y": (math.pi / 2, 0.0, 0.0), "z": (0.0, 0.0, 0.0)}[self.along]

    def inertia(self, mass: float) -> tuple[float, float, float]:
        """Principal moments (ixx, iyy, izz) about the shape's centre in the link axes (kg·m²), solid body."""
        if self.kind == "box":
            x, y, z = self.size
            return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)
        r, length = self.size
        if self.kind == "cylinder":
            axial = mass * r * r / 2
            radial = mass * (3 * r * r + length * length) / 12
        else:  # capsule: a cylinder plus two hemispheres, mass shared by volume
            v_cyl, v_sph = math.pi * r * r * length, 4 / 3 * math.pi * r**3
            m_cyl, m_sph = mass * v_cyl / (v_cyl + v_sph), mass * v_sph / (v_cyl + v_sph)
            axial = m_cyl * r * r / 2 + m_sph * 2 * r * r / 5
            # hemispheres: own moment 83/320 m r² about their centroid, centroid at length/2 + 3r/8 from the centre
            d = length / 2 + 3 * r / 8
            radial = m_cyl * (3 * r * r + length * length) / 12 + m_sph * (83 / 320 * r * r + d * d)
        return {
            "x": (axial, radial, radial),
            "y": (radial, axial, radial),
            "z": (radial, radial, axial),
        }[self.along]


def _segment(length: float, radius: float) -> Shape:
    """A capsule along x from the joint at the link origin to the next joint at x = length."""
    return Shape("capsule", (radius, length), (length / 2, 0.0, 0.0), "x")


@dataclass(frozen=True)
class Link:
    name: str
    mass: float  # kg
    shape: Shape | None
    color: str = "0.75 0.75 0.75 1"
    pad: bool = False  # a finger pad: soft, anchored friction contact (PyBullet's <contact> extension)
    collides: bool = True  # False: visual only


def _links() -> tuple[Link, ...]:
    grey, blue, dark = "0.75 0.75 0.75 1", "0.1 0.35 0.65 1", "0.2 0.2 0.2 1"
    nxt = dict(zip([j.child for j in ARM_JOINTS], [*[j.origin[0] for j in ARM_JOINTS[1:]], None], strict=True))
    radii = {
        "upperarm_roll_link": 0.05,
        "elbow_flex_link": 0.05,
        "forearm_roll_link": 0.045,
        "wrist_flex_link": 0.045,
    }
    masses = {
        "shoulder_pan_link": 2.56,
        "shoulder_lift_link": 2.66,
        "upperarm_roll_link": 2.33,
        "elbow_flex_link": 2.13,
        "forearm_roll_link": 1.66,
        "wrist_flex_link": 1.73,
        "wrist_roll_link": 0.25,
    }
    links = [
        # Base and torso are visual only: they stand in World's table slab, and nothing dgrasp simulates touches them
        # (the arm does not collide with itself).
        Link("base_link", 70.0, Shape("cylinder", (0.28, 0.36), (0.0, 0.0, 0.18)), dark, collides=False),
        # The column slides into the base; its front face carries the shoulder.
        Link("torso_lift_link", 10.0, Shape("box", (0.26, 0.30, 0.70), (0.0, 0.0, 0.0)), grey, collides=False),
        # shoulder_pan_link: the pan housing up to the shoulder lift axis at (0.117, 0, 0.06)
        Link("shoulder_pan_link", masses["shoulder_pan_link"], Shape("capsule", (0.055, 0.117), (0.0585, 0, 0.03), "x"),
             blue),
        Link("shoulder_lift_link", masses["shoulder_lift_link"], _segment(0.219, 0.055), grey),
    ]  # fmt: skip
    for name in ("upperarm_roll_link", "elbow_flex_link", "forearm_roll_link", "wrist_flex_link"):
        color = blue if name in ("elbow_flex_link", "wrist_flex_link") else grey
        links.append(Link(name, masses[name], _segment(nxt[name], radii[name]), color))
    flange = 0.04  # the wrist roll link's length along x (m)
    links.append(
        Link("wrist_roll_link", masses["wrist_roll_link"], Shape("cylinder", (0.045, flange), (flange / 2, 0, 0), "x"))
    )
    # gripper body: from the wrist roll flange to the palm face, wide enough to carry the finger tracks
    body_len = GRIPPER_OFFSET - flange + PALM_FACE
    links.append(
        Link("gripper_link", 1.52, Shape("box", (body_len, 0.13, 0.06), (PALM_FACE - body_len / 2, 0, 0)), dark)
    )
    return tuple(links)


def _finger_shape(side: int) -> Shape:
    """The finger of side +1 (right, at +y) or −1 (left): its inner face passes through the gripper's centre plane at
    zero travel, so the pad gap equals the sum of both fingers' travel."""
    tip = GRASP_OFFSET + PAD_LENGTH / 2
    length = tip - PALM_FACE
    return Shape(
        "box",
        (length, FINGER_THICKNESS, PAD_WIDTH),
        (PALM_FACE + length / 2, -side * (FINGER_Y - FINGER_THICKNESS / 2), 0.0),
    )


def _fmt(values) -> str:
    return " ".join(f"{float(v):.10g}" for v in values)


def _geometry(shape: Shape) -> str:
    if shape.kind == "box":
        return f'<box size="{_fmt(shape.size)}"/>'
    r, length = shape.size
    return f'<{shape.kind} radius="{r:.6g}" length="{length:.6g}"/>'


def _link_xml(link: Link) -> str:
    if link.shape is None:  # a frame only, like the Panda's panda_grasptarget
        return "\n".join(
            [
                f'  <link name="{link.name}">',
                '    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0"/>'
                '<inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>',
                "  </link>",
            ]
        )
    s = link.shape
    ixx, iyy, izz = s.inertia(link.mass)
    origin = f'<origin xyz="{_fmt(s.xyz)}" rpy="{_fmt(s.rpy())}"/>'
    geom = _geometry(s)
    # Soft contact with a friction anchor, as pybullet_data's Panda fingers have: rigid box-on-box pads chatter and
    # let a held cube creep down by millimetres per second.
    contact = (
        [
            "    <contact><friction_anchor/>"
            f'<lateral_friction value="{PAD_FRICTION}"/><spinning_friction value="0.1"/>'
            f'<stiffness value="{PAD_STIFFNESS}"/><damping value="{PAD_DAMPING}"/></contact>'
        ]
        if link.pad
        else []
    )
    return "\n".join(
        [
            f'  <link name="{link.name}">',
            *contact,
            "    <inertial>",
            f'      <origin xyz="{_fmt(s.xyz)}" rpy="0 0 0"/>',
            f'      <mass value="{link.mass:.6g}"/>',
            f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>',
            "    </inertial>",
            f"    <visual>{origin}<geometry>{geom}</geometry>"
            f'<material name="{link.name}_color"><color rgba="{link.color}"/></material></visual>',
            *([f"    <collision>{origin}<geometry>{geom}</geometry></collision>"] if link.collides else []),
            "  </link>",
        ]
    )


def _joint_xml(name, kind, parent, child, xyz, rpy=(0, 0, 0), axis=None, limit=None) -> str:
    lines = [
        f'  <joint name="{name}" type="{kind}">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{child}"/>',
        f'    <origin xyz="{_fmt(xyz)}" rpy="{_fmt(rpy)}"/>',
    ]
    if axis is not None:
        lines.append(f'    <axis xyz="{_fmt(axis)}"/>')
    if limit is not None:
        lower, upper, effort, velocity = limit
        lines.append(
            f'    <limit lower="{lower:.10g}" upper="{upper:.10g}" effort="{effort:.10g}" velocity="{velocity:.10g}"/>'
        )
        lines.append('    <dynamics damping="0" friction="0"/>')
    lines.append("  </joint>")
    return "\n".join(lines)


def fetch_urdf(torso_height: float = 0.0) -> str:
    """The URDF text of the Fetch arm with the torso fixed at `torso_height` (m, 0 to 0.38615)."""
    if not 0.0 <= torso_height <= TORSO_TRAVEL:
        raise ValueError(f"torso_height: must be within [0, {TORSO_TRAVEL}] m, got {torso_height}")
    parts = [
        '<?xml version="1.0"?>',
        "<!-- Generated by dgrasp.sim.fetch_urdf from the Fetch arm's published kinematics; primitives only. -->",
        f'<robot name="fetch_dgrasp"><!-- torso_lift_joint fixed at {torso_height:.6g} m -->',
    ]
    for link in _links():
        parts.append(_link_xml(link))
    x, y, z = TORSO_ORIGIN
    parts.append(_joint_xml("torso_lift_joint", "fixed", "base_link", "torso_lift_link", (x, y, z + torso_height)))
    for j in ARM_JOINTS:
        parts.append(
            _joint_xml(j.name, "revolute", j.parent, j.child, j.origin, axis=j.axis,
                       limit=(j.lower, j.upper, j.effort, j.velocity))
        )  # fmt: skip
    parts.append(_joint_xml("gripper_axis", "fixed", "wrist_roll_link", "gripper_link", (GRIPPER_OFFSET, 0, 0)))
    for side, prefix in ((1, "r"), (-1, "l")):
        link = Link(f"{prefix}_gripper_finger_link", FINGER_MASS, _finger_shape(side), "0.9 0.9 0.9 1", pad=True)
        parts.append(_link_xml(link))
        parts.append(
            _joint_xml(
                f"{prefix}_gripper_finger_joint", "prismatic", "gripper_link", link.name, (0, side * FINGER_Y, 0),
                axis=(0, side, 0), limit=(0.0, FINGER_TRAVEL, FINGER_EFFORT, FINGER_VELOCITY),
            )
        )  # fmt: skip
    # grasp frame: z along the gripper's x (the approach), y along the gripper's y (the finger motion)
    parts.append(_link_xml(Link("grasp", 0.0, None)))
    parts.append(
        _joint_xml("grasp_joint", "fixed", "gripper_link", "grasp", (GRASP_OFFSET, 0, 0), rpy=(0, math.pi / 2, 0))
    )
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def write(path: Path, torso_height: float = 0.0) -> Path:
    """Write the URDF for `torso_height` to `path` atomically (safe when several processes write the same file)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(fetch_urdf(torso_height))
    tmp.replace(path)
    return path


if __name__ == "__main__":
    print(write(ASSET))
