"""Whether a top-down grasp holds the object through the lift: where the finger pads touch its collision pieces, and
whether friction there carries its weight (pure numpy, trimesh for the pieces' hulls).

Frames and units: the object frame of dgrasp/planning/grasp.py (z up, the centre of mass at the origin), metres,
radians, newtons, kilograms. A grasp closes two fingers along the unit vector u = (cos angle, sin angle, 0) through
the origin with the grasp frame at height z. A finger's inner face is flat and vertical (a Finger: 2 half_width
wide across the closing line, from `below` under z up to `above` over it). The hold is judged on PAD, a 16 mm
square about the grasp frame; dgrasp/planning/grasp.py times the close by FINGER, the same width over the finger's
whole height. Each face is sampled every FACE_STEP; a ray from each point runs inward along
the closing line onto every convex piece. The face stops where the outermost ray meets material; the rays within
CONTACT_TOL of it are its contact patch. Where the outermost material lies inside the face's outline it touches the
flat face (a vertex, an edge or a parallel face): the contact normal n is the finger's; on the outline the face's
edge presses the surface it meets there, whose outward normal is n.

The finger presses horizontally with the gripper's force F. With the normal at angle α from the pad's outward
closing direction, the contact slides out (the object is squeezed from between the pads) unless α ≤ φ = atan μ
(the friction cone; μ the object's friction times the finger's, FINGER_FRICTION). In the vertical plane through
the closing line, a normal raised by β above the horizontal supports at most F·tan(φ − β) upward (force balance on
the pad: N(cos β + μ sin β) = F, lift N(μ cos β − sin β)); both pads together must carry LIFT_SAFETY times the
weight. Gravity's torque about the line through the two patches turns the object in the grip unless the patches'
torsional friction, μ F times each patch's radius (the rays' RMS spread), exceeds it. See Ferrari and Canny,
"Planning optimal grasps" (ICRA 1992), and Nguyen, "Constructing force-closure grasps" (IJRR 1988).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

FACE_STEP = 0.016 / 6  # m between the rays cast from a finger's face (PAD: 7 × 7 rays)
CONTACT_TOL = 0.001  # m: material within this of the pad's first touch is in its contact patch
FINGER_FRICTION = 1.0  # the Panda's fingers' lateral friction (dgrasp/sim/arm.py); PyBullet multiplies the two
CONE_SAFETY = 0.85  # a pad's normal must lie within this fraction of the friction cone's half angle
LIFT_SAFETY = 1.5  # the pads must carry this many times the object's weight (the lift accelerates it)
TORQUE_SAFETY = 1.5  # the patches' torsional friction must exceed gravity's torque about them this many times
MIN_PATCH = 0.001  # m: the smallest patch radius credited (a point contact still spreads over the contact margin)
G = 9.81  # m/s²
FAR = 1.0  # m: where the rays start, outside any object


@dataclass(frozen=True)
class Finger:
    """A finger's inner face in the grasp frame (m): `half_width` half its width across the closing line (along the
    motion), `below` how far its tip reaches under the grasp frame, `above` how far the face rises over it."""

    half_width: float
    below: float
    above: float

    def __post_init__(self):
        for name in ("half_width", "below", "above"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"Finger.{name} must be >= 0, got {getattr(self, name)!r}")

    @property
    def height(self) -> float:
        """The face's height (m)."""
        return self.below + self.above


# The Panda's finger as PyBullet collides it (dgrasp/sim/robots.py, fingertip_depth): its face from the tip, 11.2 mm
# under panda_grasptarget, 50.4 mm up, and 16 mm of its width across the closing line. The hull of
# franka_panda/meshes/collision/finger.obj is 21 mm wide, but its edges are chamfered: material 10 mm off the
# closing line meets the finger's side, not its face (random_urdf contacts in the sim), and timed by the 21 mm
# (or 29 mm, with a 4 mm margin) the close of both controllers ended where lobes the fingers pass beside begin,
# and they lifted before the pads reached the waist between the lobes (0/10 on unseen objects; 16 mm: 9-10/10).
FINGER = Finger(half_width=0.008, below=0.0112, above=0.0504)
PAD = Finger(half_width=0.008, below=0.008, above=0.008)  # the face the hold is judged on (see above)


@dataclass(frozen=True)
class PadContact:
    """One pad's first touch. `depth` how far out along the pad's outward closing direction it stops (m); `point`
    the patch's centroid (object frame, m); `normal` the patch's mean outward surface normal (unit); `cone` its
    angle from the outward closing direction (rad); `coverage` the fraction of the pad's rays in the patch;
    `radius` the patch's RMS spread about its centroid (m)."""

    depth: float
    point: np.ndarray
    normal: np.ndarray
    cone: float
    coverage: float
    radius: float


@dataclass(frozen=True)
class Hold:
    """How well a grasp holds. `margin` in [−∞, 1]: the smallest of the criteria's spare fractions (cone, lift,
    torque; > 0 holds, larger holds with more to spare); `reason` why it does not hold ("" when it does);
    `contacts` the two pads' (+u side, −u side; none when a pad meets nothing); `lift` the upward force the pads
    can carry (N); `torque` gravity's about the contact line (N·m)."""

    margin: float
    reason: str
    contacts: tuple[PadContact, ...] = ()
    lift: float = 0.0
    torque: float = 0.0

    @property
    def holds(self) -> bool:
        return self.margin > 0.0


class Piece:
    """A convex collision piece as half-spaces: outward unit `normals` (F × 3) and `offsets` (F), n·x ≤ b inside."""

    def __init__(self, points):
        import trimesh

        hull = trimesh.convex.convex_hull(np.asarray(points, dtype=float))
        self.normals = np.asarray(hull.face_normals, dtype=float)
        self.offsets = np.einsum("ij,ij->i", self.normals, hull.triangles[:, 0, :])
        self.z_range = (float(hull.vertices[:, 2].min()), float(hull.vertices[:, 2].max()))

    def cast(self, origins: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where rays `origins` + t·`direction` (t ≥ 0) enter the piece: t (inf where they miss) and the index of the
        face entered (Kay–Kajiya slabs over the half-spaces)."""
        nd = self.normals @ direction  # (F,)
        gap = self.offsets[None, :] - origins @ self.normals.T  # (R, F): b − n·o, ≥ 0 inside that half-space
        with np.errstate(divide="ignore", invalid="ignore"):
            t = gap / nd[None, :]
        enter = np.where(nd[None, :] < 0, t, -np.inf)
        leave = np.where(nd[None, :] > 0, t, np.inf)
        parallel_out = ((nd[None, :] == 0) & (gap < 0)).any(axis=1)
        face = enter.argmax(axis=1)
        t_in, t_out = enter.max(axis=1), leave.min(axis=1)
        hit = (t_in <= t_out) & (t_out >= 0) & ~parallel_out & np.isfinite(t_in)
        return np.where(hit, np.maximum(t_in, 0.0), np.inf), face


def pieces_of(parts) -> list[Piece]:
    """The convex pieces of a shape (each N × 3), skipping any without volume."""
    out = []
    for part in parts:
        p = np.asarray(part, dtype=float)
        if len(p) >= 4 and np.linalg.matrix_rank(p - p.mean(axis=0), tol=1e-9) == 3:
            out.append(Piece(p))
    return out


@functools.lru_cache(maxsize=8)
def _grid(finger: Finger) -> tuple[np.ndarray, np.ndarray]:
    """The face's sample points (across, up; m from the grasp frame) and which lie inside its outline."""
    across = np.linspace(-finger.half_width, finger.half_width, math.ceil(2 * finger.half_width / FACE_STEP) + 1)
    up = np.linspace(-finger.below, finger.above, math.ceil(finger.height / FACE_STEP) + 1)
    a, h = np.meshgrid(across, up)
    inside = (np.abs(a) < finger.half_width) & (h > -finger.below) & (h < finger.above)
    return np.stack([a.ravel(), h.ravel()], axis=1), inside.ravel()


def pad_contact(pieces: list[Piece], angle: float, z: float, side: int, finger: Finger = PAD) -> PadContact | None:
    """The first touch of the finger on the `side` (+1: the +u side) closing along `angle` with the grasp frame at
    height `z` (object frame), or None when it meets no piece."""
    u = side * np.array([math.cos(angle), math.sin(angle), 0.0])
    v = np.array([-u[1], u[0], 0.0])
    g, inside = _grid(finger)
    origins = FAR * u + np.outer(g[:, 0], v) + np.outer(z + g[:, 1], [0.0, 0.0, 1.0])
    t = np.full(len(origins), np.inf)
    normals = np.zeros((len(origins), 3))
    for piece in pieces:
        if piece.z_range[1] < z - finger.below or piece.z_range[0] > z + finger.above:
            continue
        ti, face = piece.cast(origins, -u)
        nearer = ti < t
        t = np.where(nearer, ti, t)
        normals[nearer] = piece.normals[face[nearer]]
    if not np.isfinite(t).any():
        return None
    patch = t <= t.min() + CONTACT_TOL
    points = origins[patch] - np.outer(t[patch], u)
    # the outermost material: inside the pad's outline it touches the pad's flat face (normal u); on the outline
    # the pad's edge presses the surface there, whose normal is the contact's
    first = t <= t.min() + 1e-9
    n = u if (first & inside).any() else normals[first].sum(axis=0)
    n = n / np.linalg.norm(n)
    centre = points.mean(axis=0)
    spread = points - centre
    spread -= np.outer(spread @ u, u)  # in the pad's plane
    radius = float(np.sqrt((spread**2).sum(axis=1).mean()))
    cone = float(math.acos(np.clip(n @ u, -1.0, 1.0)))
    return PadContact(FAR - float(t.min()), centre, n, cone, float(patch.mean()), radius)


def hold(
    pieces: list[Piece], angle: float, z: float, mass: float, friction: float, force: float, finger: Finger = PAD
) -> Hold:
    """How well closing along `angle` (rad) with the grasp frame at height `z` (object frame, m) holds an object of
    `mass` (kg) and `friction` squeezed with `force` (N per finger) by `finger`s; see the module's docstring."""
    contacts = tuple(pad_contact(pieces, angle, z, side, finger) for side in (1, -1))
    if any(c is None for c in contacts):
        return Hold(-math.inf, "a finger pad meets no material")
    mu = friction * FINGER_FRICTION
    phi = math.atan(mu)
    cone_limit = CONE_SAFETY * phi
    worst = max(c.cone for c in contacts)
    lift = sum(force * math.tan(phi - math.asin(float(np.clip(c.normal[2], -1, 1)))) for c in contacts)
    need = LIFT_SAFETY * mass * G
    axis = contacts[0].point - contacts[1].point
    axis /= np.linalg.norm(axis)
    weight = np.array([0.0, 0.0, -mass * G])
    torque = abs(float(np.cross(-contacts[1].point, weight) @ axis))  # about the line through the patches
    resist = mu * force * sum(max(c.radius, MIN_PATCH) for c in contacts)
    margins = {
        "cone": 1.0 - worst / cone_limit,
        "lift": 1.0 - need / lift if lift > 0 else -math.inf,
        "torque": 1.0 - TORQUE_SAFETY * torque / resist,
    }
    margin = min(margins.values())
    reasons = {
        "cone": f"a pad's surface normal is {math.degrees(worst):.0f}° off the closing line, outside "
        f"{CONE_SAFETY:g} × the friction cone ({math.degrees(phi):.0f}° at μ {mu:g}): the squeeze pushes it out",
        "lift": f"the pads carry {max(lift, 0.0):.2f} N upward, less than {LIFT_SAFETY:g} × the weight ({need:.2f} N)",
        "torque": f"gravity's torque about the contact line ({torque * 1000:.1f} N·mm) turns it in the pads "
        f"(they resist {resist * 1000:.1f} N·mm)",
    }
    reason = "" if margin > 0 else reasons[min(margins, key=margins.get)]
    return Hold(margin, reason, contacts, lift, torque)
