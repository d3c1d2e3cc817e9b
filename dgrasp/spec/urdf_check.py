"""Whether `object.urdf` is a URDF the simulator can build (pure: XML parsing and file lookups, no pybullet).

dgrasp reads the first link's collision meshes itself (dgrasp.sim.objects.urdf_vertices: Wavefront OBJ files, their
names relative to the URDF's folder) and PyBullet's loadURDF loads the whole file, visual meshes too, where a
missing mesh fails the load. So a URDF passes when its root is <robot> with at least one <link>, the first link has
a collision <mesh> in an OBJ file with vertices, every <origin> and mesh `scale` are three numbers, and every mesh
file it names exists: as dgrasp reads it for the collision meshes of the first link, as PyBullet looks it up
(`package://` dropped; the URDF's folder and the folders above it) for the rest.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from pathlib import Path

MAX_URDF_BYTES = 4 * 1024 * 1024  # an object's URDF is a few kB
PARENT_LEVELS = 4  # PyBullet also looks for a mesh this many folders above the URDF's


class UrdfError(ValueError):
    """Why a URDF cannot be built (one line)."""


def check_urdf(path: str | Path) -> None:
    """Raise UrdfError saying why the URDF at `path` cannot be built; return None if it can."""
    p = Path(path)
    stat = p.stat()
    problem = _problem(str(p.resolve()), stat.st_size, stat.st_mtime_ns)
    if problem:
        raise UrdfError(problem)


@functools.lru_cache(maxsize=64)
def _problem(path: str, size: int, mtime_ns: int) -> str:
    """The first problem of the URDF file (keyed by its size and mtime, so an edited file is checked again)."""
    if size > MAX_URDF_BYTES:
        return f"{size} bytes; a URDF is at most {MAX_URDF_BYTES} bytes"
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, UnicodeDecodeError, ValueError) as exc:
        return f"not a URDF: not valid XML ({str(exc).splitlines()[0]})"
    except OSError as exc:
        return f"cannot be read ({type(exc).__name__})"
    if root.tag != "robot":
        return f"not a URDF: its root element is <{root.tag}>, not <robot>"
    links = root.findall("link")
    if not links:
        return "not a URDF: it has no <link>"
    folder = Path(path).parent
    for element in root.iter("origin"):
        for attr in ("xyz", "rpy"):
            if not _numbers(element.get(attr, "0 0 0")):
                return f"an <origin> {attr}={element.get(attr)!r} is not three numbers"
    collision_meshes = []
    for collision in links[0].findall("collision"):
        mesh = collision.find("geometry/mesh")
        if mesh is not None:
            collision_meshes.append(mesh)
    if not collision_meshes:
        name = links[0].get("name", "")
        return f"its first link {name!r} has no collision <mesh> (dgrasp reads the object's shape from it)"
    for mesh in root.iter("mesh"):
        name = mesh.get("filename")
        if not name:
            return "a <mesh> has no filename"
        if not _numbers(mesh.get("scale", "1 1 1")):
            return f"mesh {name}: scale {mesh.get('scale')!r} is not three numbers"
        if mesh in collision_meshes:
            found = folder / name  # as dgrasp.sim.objects.urdf_vertices reads it
            if not found.is_file():
                return f"mesh file {name} not found (collision meshes are read relative to the URDF's folder {folder})"
            if not _has_vertices(found):
                return f"mesh file {name} is not a Wavefront OBJ with vertices (`v x y z` lines)"
        elif _pybullet_mesh(folder, name) is None:
            return f"mesh file {name} not found (looked for relative to {folder} and the folders above it)"
    return ""


def _numbers(text: str) -> bool:
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        return False
    return len(values) == 3 and all(math.isfinite(v) for v in values)


def _pybullet_mesh(folder: Path, name: str) -> Path | None:
    """Where PyBullet's URDF importer finds a mesh: `package://` dropped, then the URDF's folder or one above it."""
    name = name.removeprefix("package://").removeprefix("file://")
    if Path(name).is_absolute():
        return Path(name) if Path(name).is_file() else None
    for level in range(PARENT_LEVELS + 1):
        candidate = folder.joinpath(*[".."] * level, name)
        if candidate.is_file():
            return candidate
    return None


def _has_vertices(path: Path) -> bool:
    """Whether the file has a `v x y z` line (read line by line: it stops at the first)."""
    try:
        with path.open("rb") as f:
            return any(line.startswith(b"v ") for line in f)
    except OSError:
        return False
