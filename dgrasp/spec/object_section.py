"""The object section of a spec: its shape and the keys each shape reads (dgrasp/sim/objects.py builds them)."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, model_validator

from dgrasp.spec.types import Int, Num, Section
from dgrasp.spec.urdf_check import UrdfError, check_urdf

SHAPE_KEYS = {  # the keys each object.shape reads, besides mass and friction
    "cube": ("size",),
    "cuboid": ("dims",),
    "cylinder": ("radius", "height"),
    "mesh": ("urdf", "scale"),
    "random_urdf": ("index", "scale"),
}
MESH_FOOTPRINT = 0.1  # m: the footprint assumed for a mesh's path extent and carrier plate before it is loaded


def mesh_urdf(name: str) -> Path | None:
    """The URDF file `object.urdf` names: a path, or else a file inside pybullet_data (found without importing it);
    None when neither exists."""
    given = Path(name)
    if given.is_file():
        return given
    found = importlib.util.find_spec("pybullet_data")
    if found is None or found.origin is None:
        return None
    inside = Path(found.origin).parent / name
    return inside if inside.is_file() else None


def random_urdf(index: int) -> Path | None:
    """pybullet_data's random_urdfs/NNN/NNN.urdf for `index` (found without importing it); None when absent."""
    try:
        found = importlib.util.find_spec("pybullet_data")
    except ImportError:  # a test run that blocks the simulator's packages
        return None
    if found is None or found.origin is None:
        return None
    path = Path(found.origin).parent / "random_urdfs" / f"{index:03d}" / f"{index:03d}.urdf"
    return path if path.is_file() else None


class ObjectSpec(Section):
    shape: Literal["cube", "cuboid", "cylinder", "mesh", "random_urdf"] = Field(
        "cube",
        description="Object shape: cube (size), cuboid (dims), cylinder (radius, height, standing), mesh "
        "(urdf, scale) or random_urdf (index, scale: one of pybullet_data's 1000 random_urdfs).",
    )
    size: Annotated[Num, Field(gt=0.01, le=0.1)] = Field(0.05, description="Cube edge length (m).")
    dims: tuple[Num, Num, Num] | None = Field(None, description="Cuboid edges along its x, y, z (m).")
    radius: Annotated[Num, Field(gt=0.005, le=0.1)] | None = Field(None, description="Cylinder radius (m).")
    height: Annotated[Num, Field(gt=0.005, le=0.3)] | None = Field(None, description="Cylinder height (m).")
    urdf: str | None = Field(
        None, description="Mesh object: a URDF path, or a name inside pybullet_data such as duck_vhacd.urdf."
    )
    index: Annotated[Int, Field(ge=0, le=999)] | None = Field(None, description="random_urdf: which one (0–999).")
    scale: Annotated[Num, Field(gt=0, le=10)] = Field(1.0, description="Scale of a mesh or random_urdf object.")
    mass: Annotated[Num, Field(gt=0, le=5)] = Field(0.1, description="Object mass (kg).")
    friction: Annotated[Num, Field(gt=0, le=2)] = Field(0.8, description="Lateral friction coefficient.")

    @model_validator(mode="after")
    def _keys_of_the_shape(self) -> ObjectSpec:
        wanted = SHAPE_KEYS[self.shape]
        for key in ("dims", "radius", "height", "urdf", "index"):
            value = getattr(self, key)
            if key in wanted and value is None:
                raise ValueError(f"object.{key}: required by object.shape {self.shape}")
            if key not in wanted and value is not None:
                raise ValueError(f"object.{key}: not a key of object.shape {self.shape} (it reads {', '.join(wanted)})")
        if self.dims is not None and not all(0.005 < d <= 0.3 for d in self.dims):
            raise ValueError(f"object.dims: every edge must be in (0.005, 0.3] m, got {list(self.dims)}")
        if self.urdf is not None:
            found = mesh_urdf(self.urdf)
            if found is None:
                raise ValueError(f"object.urdf: no such file {self.urdf!r} (nor inside pybullet_data)")
            try:
                check_urdf(found)
            except UrdfError as exc:
                raise ValueError(f"object.urdf: {found}: {exc}") from None
        if self.index is not None:  # pybullet_data's own meshes are checked too: random_urdf 168's vertices are NaN
            found = random_urdf(self.index)
            try:
                if found is not None:  # without pybullet_data, the simulator says so
                    check_urdf(found)
            except UrdfError as exc:
                raise ValueError(f"object.index: random_urdf {self.index}: {found}: {exc}") from None
        return self

    @property
    def footprint(self) -> float:
        """The object's largest extent on the table (m): the cube's edge, a cuboid's or cylinder's diagonal or
        diameter; a mesh is assumed MESH_FOOTPRINT."""
        if self.shape == "cube":
            return self.size
        if self.shape == "cuboid":
            return float((self.dims[0] ** 2 + self.dims[1] ** 2) ** 0.5)
        if self.shape == "cylinder":
            return 2 * self.radius
        return MESH_FOOTPRINT
