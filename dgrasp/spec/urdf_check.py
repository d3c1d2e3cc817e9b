"""Whether `object.urdf` is a URDF the simulator can build (pure: XML parsing and file lookups, no pybullet).

dgrasp reads the first link's collision meshes itself (dgrasp.sim.objects.urdf_vertices: Wavefront OBJ files, their
names relative to the URDF's folder) and PyBullet's loadURDF loads the whole file, visual meshes too, where a
missing mesh fails the load. So a URDF passes when its root is <robot> with at least one <link>, the first link has
a collision <mesh> in an OBJ file with vertices, every <origin> and mesh `scale` are three numbers, every <mass> and
<inertia> value is finite (masses and inertia diagonals not negative, the first link's mass positive), and every
mesh file it names exists and is at most MAX_MESH_BYTES: as dgrasp reads it for the collision meshes of the first
link (each of their `v x y z` lines three finite numbers within ±MAX_VERTEX, in the mesh's units), as PyBullet looks
it up (`package://` dropped; the URDF's folder and the folders above it) for the rest.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from pathlib import Path

MAX_URDF_BYTES = 4 * 1024 * 1024  # an object's URDF is a few kB
MAX_MESH_BYTES = 8 * 1024 * 1024  # pybullet_data's largest object mesh, duck.obj, is 233 kB; a random_urdf's < 100 kB
MAX_VERTEX = 1e6  # |vertex coordinate| in a mesh's units: beyond it, the object's extent overflows when squared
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
    problem = _inertial_problem(links)
    if problem:
        return problem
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
        else:
            found = _pybullet_mesh(folder, name)
            if found is None:
                return f"mesh file {name} not found (looked for relative to {folder} and the folders above it)"
        try:
            size = found.stat().st_size
        except OSError as exc:
            return f"mesh file {name} cannot be read ({type(exc).__name__})"
        if size > MAX_MESH_BYTES:
            return f"mesh file {name} is {size} bytes; a mesh is at most {MAX_MESH_BYTES} bytes"
        if mesh in collision_meshes:
            problem = _vertices_problem(found)
            if problem:
                return f"mesh file {name}: {problem}"
    return ""


def _inertial_problem(links: list[ET.Element]) -> str:
    """The first <mass> or <inertia> value of the links that is not finite, or negative (a diagonal), or not
    positive (the first link's mass: it is the object's body, and a zero mass would make PyBullet fix it)."""
    for i, link in enumerate(links):
        for element in link.iter("mass"):
            problem = _value(element.get("value"), positive=i == 0, diagonal=True)
            if problem:
                return f"<mass> value={element.get('value')!r} {problem}"
        for element in link.iter("inertia"):
            for attr in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
                problem = _value(element.get(attr, "0"), positive=False, diagonal=attr in ("ixx", "iyy", "izz"))
                if problem:
                    return f"<inertia> {attr}={element.get(attr)!r} {problem}"
    return ""


def _value(text: str | None, positive: bool, diagonal: bool = False) -> str:
    """Why `text` is not a finite number (`positive`: above 0; `diagonal`: not negative), or "" if it is."""
    try:
        value = float(text or "")
    except ValueError:
        return "is not a number"
    if not math.isfinite(value):
        return "is not finite"
    if positive and value <= 0:
        return "is not positive"
    if diagonal and value < 0:
        return "is negative"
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


def _vertices_problem(path: Path) -> str:
    """Why the OBJ file (at most MAX_MESH_BYTES) does not give vertices as dgrasp.sim.objects.obj_vertices reads
    them (its text's lines; `v` lines, the first three numbers of each): unreadable, none, or one not three finite
    numbers within ±MAX_VERTEX; "" if it does."""
    try:
        text = path.read_text()  # as obj_vertices reads it, so both see the same lines
    except (OSError, UnicodeDecodeError) as exc:
        return f"cannot be read as text ({type(exc).__name__})"
    count = 0
    for number, line in enumerate(text.splitlines(), 1):
        if not line.startswith("v "):
            continue
        count += 1
        fields = line.split()[1:4]
        try:
            values = [float(v) for v in fields]
        except ValueError:
            values = []
        if len(values) != 3 or not all(math.isfinite(v) and abs(v) <= MAX_VERTEX for v in values):
            shown = line if len(line) <= 60 else line[:57] + "..."
            return f"line {number} {shown!r} is not a vertex of three finite numbers within ±{MAX_VERTEX:,.0f}"
    return "" if count else "not a Wavefront OBJ with vertices (`v x y z` lines)"
