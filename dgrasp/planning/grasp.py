"""Top-down antipodal grasps from an object's collision geometry (pure numpy).

The object frame is the object's body frame at rest on the carrier, turned so that its rest yaw is zero: z up,
origin at the body's origin (its centre of mass). Angles are in the table plane (rad). A grasp closes the fingers
along `angle` (the object frame's closing direction); the grasp frame's yaw is the closing direction minus a quarter
turn (the fingers close along the grasp frame's y axis, dgrasp/motion.py), so

    grasp yaw = object yaw + angle − π/2   (mod π: a parallel gripper is symmetric).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dgrasp.planning.hold import FINGER, Finger, hold, pieces_of

CLEARANCE = 0.008  # m each side between a finger and the object when the gripper is open
FINGER_REACH = 0.04  # m: how far below the top of an object the finger pads' centre may go (finger length)
PAD_FLOOR = 0.012  # m: the pads' centre stays this high above the carrier (fingertips clear of it)
SAMPLED_ANGLES = 180  # closing directions tried besides the hull's edge normals
ELONGATION = 1.5  # a footprint has a principal axis when its spread along it is this many times that across it
LIFT_SAFETY = 1.5  # the grip's friction must hold this many times the object's weight
GRIP_SLACK = 0.01  # m: a closing direction whose pads touch this much inside the object's width there is preferred
HOLD_TIE = 0.1  # directions whose hold margins are within this of the best count as equally good (the narrowest wins)
SWEEP_STEP = 0.001  # m between the positions along the motion of a grasp's sweep


@dataclass(frozen=True)
class Grasp:
    """A top-down grasp in the object frame.

    `angle` closing direction (rad, in [0, π)); `width` the object's width along it about the body origin (m, twice
    the farthest extent: the fingers close symmetrically about the grasp point); `z` grasp-frame height above the
    carrier surface (m); `height` the object's height (m); `half` the footprint's half-extents along the grasp
    frame's x axis and along the closing direction (m); `symmetric` a four-fold footprint (the cube), which any
    quarter turn grasps, so the grasp yaw follows the path's heading; `grip` the pads' opening when they first touch
    the object through its centre (m), narrower than `width` at a waist; `sweep` the (s, reach) of the material that
    passes the pads as the object moves across the closing line (sweep_reach), by which a waiting hand times its
    close (dgrasp/closing.py).
    """

    angle: float
    width: float
    z: float
    height: float
    half: tuple[float, float]
    symmetric: bool = False
    axis: float = float("nan")  # the footprint's long axis in the object frame (rad, mod π); NaN when it has none
    grip: float = float("nan")  # the pads' opening at first touch through the centre (m, grip_width)
    sweep: tuple[tuple[float, float], ...] = ()  # (s, reach) of the material passing the pads (m, sweep_reach)
    hold: float = float("nan")  # the pads' hold margin (dgrasp/planning/hold.py; > 0 holds); NaN when not judged

    @property
    def yaw_offset(self) -> float:
        """Grasp yaw minus object yaw (rad)."""
        return self.angle - np.pi / 2


@dataclass(frozen=True)
class Load:
    """What a grip must hold: the object's `mass` (kg) and `friction`, and the `force` of each finger (N)."""

    mass: float
    friction: float
    force: float


@dataclass(frozen=True)
class Ungraspable:
    """No top-down grasp fits: why, in words."""

    detail: str


def convex_hull_2d(points) -> np.ndarray:
    """The convex hull of points in the plane, counter-clockwise, without repeated or collinear points
    (Andrew's monotone chain)."""
    p = np.unique(np.round(np.asarray(points, dtype=float)[:, :2], 12), axis=0)
    if len(p) < 3:
        return p

    def chain(pts):
        out: list = []
        for q in pts:
            while len(out) >= 2 and _cross(out[-1] - out[-2], q - out[-2]) <= 0:
                out.pop()
            out.append(q)
        return out[:-1]

    return np.array(chain(p) + chain(p[::-1]))


def pad_height(vertices) -> float:
    """Where the finger pads' centre goes above the carrier (m): half the object's height, but no more than
    FINGER_REACH below its top and no less than PAD_FLOOR."""
    z = np.asarray(vertices, dtype=float)[:, 2]
    height = float(z.max() - z.min())
    return max(height / 2, height - FINGER_REACH, PAD_FLOOR)


def _cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def closing_directions(hull: np.ndarray) -> np.ndarray:
    """Candidate closing directions (rad, [0, π)): every hull edge's normal (where a hull's width is narrowest) and
    SAMPLED_ANGLES evenly spaced ones."""
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.mod(np.arctan2(edges[:, 0], -edges[:, 1]), np.pi)
    return np.concatenate([normals, np.linspace(0.0, np.pi, SAMPLED_ANGLES, endpoint=False)])


def symmetric_extent(hull: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """For each direction, the hull's farthest extent from the origin along it (m)."""
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return np.abs(hull @ u.T).max(axis=0)


def synthesize(
    vertices,
    opening: float,
    clearance: float = CLEARANCE,
    symmetric: bool = False,
    parts=None,
    load: Load | None = None,
) -> Grasp | Ungraspable:
    """The narrowest top-down grasp of an object whose collision shape has `vertices` (N × 3, object frame, m, the
    lowest on the carrier surface at z = min z) that fits a gripper opening `opening` (m) with `clearance` each side.

    The convex hull is projected onto the table plane; among its edge normals and sampled directions the one with
    the smallest width about the origin is chosen; the grasp height is half the object's height, but no more than
    FINGER_REACH below its top and no less than PAD_FLOOR. `parts` (the convex pieces of a compound shape, each
    N × 3, same frame) rule out directions whose finger pads, closing through the origin, would meet no piece
    (a concave object whose centre of mass lies in a gap), and the narrowest direction whose pads touch within
    GRIP_SLACK of its width is preferred to narrower ones with a waist at the pads. With a `load` (mass, friction,
    grip force) the directions are ranked by how well their pads hold it instead (rank_by_hold), and an object that
    no fitting direction holds is Ungraspable; the symmetric cube keeps the width rule.
    """
    v = np.asarray(vertices, dtype=float)
    hull = convex_hull_2d(v)
    if len(hull) < 3:
        return Ungraspable("the collision shape has no area seen from above")
    angles = closing_directions(hull)
    widths = np.round(2 * symmetric_extent(hull, angles), 9)
    room = opening - 2 * clearance
    if widths.min() > room:
        return Ungraspable(
            f"narrowest top-down width {widths.min() * 100:.1f} cm exceeds the opening {opening * 100:.1f} cm less "
            f"{clearance * 1000:.0f} mm clearance each side"
        )
    bottom, top = float(v[:, 2].min()), float(v[:, 2].max())
    height, z = top - bottom, pad_height(v)
    pieces = [v] if parts is None else parts
    fits = [int(i) for i in np.argsort(widths, kind="stable") if widths[i] <= room]
    grips = {i: grip_width(pieces, float(angles[i]), bottom + z) for i in fits}
    # a waist: fingers that close to the widest part meet the object's material only later, by which time the
    # moving object has gone on; fingers timed for the waist meet the wider part first, too early
    even = [i for i in fits if grips[i] > 0 and grips[i] >= widths[i] - GRIP_SLACK]
    order = even or [i for i in fits if grips[i] > 0][:1]
    margins: dict[int, float] = {}
    if load is not None and not symmetric and fits:
        preferred = even + [i for i in fits if i not in even]  # even grips first, each group narrowest first
        ranked = rank_by_hold(pieces, angles, preferred, bottom + z, load)
        if not ranked.order:
            return Ungraspable(ranked.why)
        order, margins = ranked.order, ranked.margins
    for i in order:
        angle = float(angles[i])
        width = float(2 * symmetric_extent(hull, angles[i : i + 1])[0])
        across = float(symmetric_extent(hull, np.array([angle + np.pi / 2]))[0])
        sweep = sweep_reach(pieces, angle, bottom + z - FINGER.below)
        grip = grips[i] if grips[i] > 0 else width
        margin = margins.get(i, float("nan"))
        return Grasp(angle, width, z, height, (across, width / 2), symmetric, principal_axis(hull), grip, sweep, margin)
    return Ungraspable("no closing direction that fits brings the finger pads onto the object")


@dataclass(frozen=True)
class Ranked:
    """Closing directions (indices) that hold, best first, their hold margins, and why none does when `order` is
    empty."""

    order: list[int]
    margins: dict[int, float]
    why: str = ""


def rank_by_hold(pieces, angles: np.ndarray, fits: list[int], z: float, load: Load) -> Ranked:
    """The fitting directions whose pads, at height z (object frame, m), hold the load (dgrasp/planning/hold.py),
    ordered: those within HOLD_TIE of the best margin first, in the order of `fits`;
    then the rest by margin."""
    solids = pieces_of(pieces)
    holds = {i: hold(solids, float(angles[i]), z, load.mass, load.friction, load.force) for i in fits}
    good = [i for i in fits if holds[i].holds]
    if not good:
        best = max(fits, key=lambda i: holds[i].margin)
        return Ranked(
            [],
            {},
            f"no closing direction that fits holds it; the best ({math.degrees(angles[best]):.0f}°): "
            f"{holds[best].reason}",
        )
    top = max(holds[i].margin for i in good)
    near = [i for i in good if holds[i].margin >= top - HOLD_TIE]
    rest = sorted((i for i in good if i not in near), key=lambda i: -holds[i].margin)
    return Ranked(near + rest, {i: holds[i].margin for i in good})


def grip_width(parts, angle: float, z: float, finger: Finger = FINGER) -> float:
    """How far apart the fingers are when they first touch the object (m), closing symmetrically along `angle`
    through the origin with the grasp frame at height z: twice the farthest reach along the closing line of the
    material the fingers' faces sweep (within finger.half_width of the line across it, from finger.below under z to
    finger.above over it), from each convex piece clipped to that slab and band; 0 when no piece reaches into it."""
    u = np.array([math.cos(angle), math.sin(angle)])
    across = np.array([-u[1], u[0]])
    reach = 0.0
    for part in parts:
        section = slab(part, z - finger.below, z + finger.above)
        if len(section) < 3:
            continue
        polygon = clip_to_band(convex_hull_2d(section), across, 0.0, finger.half_width)
        if len(polygon):
            reach = max(reach, float(np.abs(polygon @ u).max()))
    return 2 * reach


def sweep_reach(
    parts, angle: float, z_low: float, step: float = SWEEP_STEP, finger: Finger = FINGER
) -> tuple[tuple[float, float], ...]:
    """(s, reach) pairs: for positions s along the motion axis (m, object frame, a grid through 0), half the span
    along the closing line (m) of the material within finger.half_width of s along the motion, from every convex
    piece clipped to the height the fingers' faces cover, from `z_low` (the fingertips) up finger.height (what lies
    lower passes beneath them); 0 where there is none. Half the span, not the farther side's reach: the pads hold
    material off the closing line when their gap is its span (the first to touch pushes it across to the other)."""
    c = np.array([math.cos(angle), math.sin(angle)])
    m = np.array([-c[1], c[0]])
    sections = [slab(p, z_low, z_low + finger.height) for p in parts]
    polygons = [convex_hull_2d(q) for q in sections if len(q) >= 3]
    polygons = [p for p in polygons if len(p) >= 3]
    extent = max((float(np.abs(p @ m).max()) for p in polygons), default=0.0) + finger.half_width
    n = math.ceil(extent / step)
    s = np.arange(-n, n + 1) * step
    hi, lo = np.full(len(s), -np.inf), np.full(len(s), np.inf)
    for polygon in polygons:
        top, bottom = _band_span(polygon @ m, polygon @ c, s, finger.half_width)
        hi, lo = np.maximum(hi, top), np.minimum(lo, bottom)
    reach = np.where(hi >= lo, (hi - lo) / 2, 0.0)
    return tuple(zip(s.tolist(), reach.tolist(), strict=True))


def slab(points, z_lo: float, z_hi: float) -> np.ndarray:
    """The part of a convex piece (the hull of `points`, N × 3, m) between heights z_lo and z_hi: its points in the
    slab and where the segments between its points cross the slab's two planes (their hull is the clipped piece);
    0 × 3 when it lies outside."""
    p = np.asarray(points, dtype=float)
    z = p[:, 2]
    out = [p[(z >= z_lo) & (z <= z_hi)]]
    for level in (z_lo, z_hi):
        lo, hi = p[z < level], p[z > level]
        if len(lo) and len(hi):
            w = (level - lo[:, None, 2]) / (hi[None, :, 2] - lo[:, None, 2])  # (L, H) in (0, 1)
            out.append((lo[:, None, :] + w[..., None] * (hi[None, :, :] - lo[:, None, :])).reshape(-1, 3))
    return np.concatenate(out)


def _band_span(pm: np.ndarray, pc: np.ndarray, s: np.ndarray, half: float) -> tuple[np.ndarray, np.ndarray]:
    """(max c, min c) over a convex polygon (vertex coordinates pm along the motion, pc along the closing line, m)
    within `half` of each s along the motion (−inf, +inf where it is not): at a vertex inside the band or where an
    edge crosses one of the band's two lines."""
    inside = np.abs(pm[None, :] - s[:, None]) <= half
    hi = np.where(inside, pc[None, :], -np.inf).max(axis=1)
    lo = np.where(inside, pc[None, :], np.inf).min(axis=1)
    qm, qc = np.roll(pm, -1), np.roll(pc, -1)
    for line in (s - half, s + half):
        u = (line[:, None] - pm[None, :]) / np.where(qm != pm, qm - pm, np.inf)[None, :]
        crossing = (u >= 0) & (u <= 1) & (qm != pm)[None, :]
        c = pc + u * (qc - pc)
        hi = np.maximum(hi, np.where(crossing, c, -np.inf).max(axis=1))
        lo = np.minimum(lo, np.where(crossing, c, np.inf).min(axis=1))
    return hi, lo


def clip_to_band(polygon: np.ndarray, axis: np.ndarray, centre: float, half: float) -> np.ndarray:
    """The part of a convex polygon within `half` of `centre` along the unit vector `axis` (m)."""
    return _clip(_clip(polygon, axis, centre + half), -axis, half - centre)


def _clip(polygon: np.ndarray, normal: np.ndarray, limit: float) -> np.ndarray:
    """The part of a convex polygon where normal·x <= limit (Sutherland–Hodgman, one half-plane)."""
    if len(polygon) == 0:
        return polygon
    out = []
    d = polygon @ normal - limit
    for i in range(len(polygon)):
        j = (i + 1) % len(polygon)
        if d[i] <= 0:
            out.append(polygon[i])
        if (d[i] < 0) != (d[j] < 0) and d[i] != d[j]:
            out.append(polygon[i] + (polygon[j] - polygon[i]) * (d[i] / (d[i] - d[j])))
    return np.array(out).reshape(-1, 2)


def principal_axis(points, elongation: float = ELONGATION, weights=None) -> float:
    """The direction (rad, in [0, π)) of the larger principal axis of points in the plane, or NaN when the larger
    spread is under `elongation` times the smaller (no axis to see: a square, a disc)."""
    p = np.asarray(points, dtype=float)[:, :2]
    w = np.ones(len(p)) if weights is None else np.asarray(weights, dtype=float)
    d = p - np.average(p, axis=0, weights=w)
    return covariance_axis((d * w[:, None]).T @ d / w.sum(), elongation)


def covariance_axis(cov: np.ndarray, elongation: float = ELONGATION) -> float:
    """The direction (rad, in [0, π)) of the larger principal axis of a 2 × 2 covariance, or NaN when its larger
    variance is under `elongation` times the smaller."""
    values, vectors = np.linalg.eigh(cov)
    if not values[1] > elongation * max(values[0], 1e-18):
        return float("nan")
    major = vectors[:, 1]
    return float(np.mod(np.arctan2(major[1], major[0]), np.pi))


def too_heavy(mass: float, friction: float, force: float, g: float = 9.81) -> str:
    """Why two fingers squeezing with `force` (N) cannot lift `mass` (kg) at friction `friction`, or ""."""
    hold = 2 * friction * force
    need = LIFT_SAFETY * mass * g
    if hold < need:
        return f"the grip holds {hold:.1f} N by friction, less than {LIFT_SAFETY:g} × the weight ({need:.1f} N)"
    return ""


def grasp_yaw(object_yaw: float, grasp: Grasp) -> float:
    """The grasp frame's yaw (rad) that closes along the grasp's direction on an object at `object_yaw`."""
    return float(object_yaw + grasp.yaw_offset)


def start_yaw(heading: float, grasp: Grasp) -> float:
    """The object's yaw (rad) at which its grasp closes across the motion (grasp yaw = heading): how objects are
    laid on the carrier, narrow side across it."""
    return float(np.remainder(heading - grasp.yaw_offset + np.pi / 2, np.pi) - np.pi / 2)


def quaternion_matrix(q) -> np.ndarray:
    """Rotation matrix of a quaternion (x, y, z, w)."""
    x, y, z, w = (float(c) for c in q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
