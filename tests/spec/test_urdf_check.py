"""object.urdf is checked when the spec is: a file that is not a URDF, or whose meshes are missing, is refused with
the key named (pure: no simulator)."""

import pytest

from dgrasp.spec import SpecError, validate_spec

OBJ = "o part\nv 0 0 0\nv 0.03 0 0\nv 0 0.03 0\nv 0 0 0.03\nf 1 2 3\n"


def urdf(collision='<mesh filename="part.obj" scale="1 1 1"/>', visual='<mesh filename="part.obj"/>', extra=""):
    return f"""<?xml version="1.0"?>
<robot name="thing">
  <link name="base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.1"/></inertial>
    <visual><geometry>{visual}</geometry></visual>
    <collision><origin xyz="0 0 0"/><geometry>{collision}</geometry></collision>{extra}
  </link>
</robot>
"""


def spec_with(path):
    return validate_spec({"object": {"shape": "mesh", "urdf": str(path)}}, "spec.yaml")


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "part.obj").write_text(OBJ)
    return tmp_path


def test_a_good_urdf_passes_and_package_paths_resolve_as_pybullet_does(folder):
    (folder / "meshes").mkdir()
    (folder / "meshes" / "skin.obj").write_text(OBJ)
    good = folder / "good.urdf"
    good.write_text(urdf(visual='<mesh filename="package://meshes/skin.obj"/>'))
    assert spec_with(good).object.urdf == str(good)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("\x00\x01binary\xff", "not valid XML"),
        ("shape: not xml at all\n", "not valid XML"),
        ("<html><body>a page</body></html>", "root element is <html>"),
        ('<robot name="r"></robot>', "no <link>"),
        (urdf(collision='<box size="0.03 0.03 0.03"/>'), "no collision <mesh>"),
        (urdf(collision='<mesh filename="gone.obj"/>'), "mesh file gone.obj not found"),
        (urdf(collision='<mesh filename="package://part.obj"/>'), "package://part.obj not found"),
        (urdf(visual='<mesh filename="missing_visual.dae"/>'), "missing_visual.dae not found"),
        (urdf(collision='<mesh filename="empty.obj"/>'), "not a Wavefront OBJ with vertices"),
        (urdf(collision='<mesh filename="part.obj" scale="big"/>'), "scale 'big' is not three numbers"),
        (urdf(extra='<visual><origin xyz="0 nan 0"/><geometry><box size="1 1 1"/></geometry></visual>'), "xyz"),
    ],
)
def test_a_file_that_is_not_a_buildable_urdf_is_refused_naming_object_urdf(folder, text, fragment):
    (folder / "empty.obj").write_text("# no vertices\nf 1 2 3\n")
    bad = folder / "bad.urdf"
    bad.write_bytes(text.encode("latin-1"))
    with pytest.raises(SpecError) as err:
        spec_with(bad)
    assert err.value.key == "object.urdf" and fragment in err.value.message
    assert str(bad) in err.value.message and "\n" not in str(err.value)


def test_an_edited_urdf_is_checked_again(folder):
    path = folder / "thing.urdf"
    path.write_text(urdf())
    spec_with(path)
    path.write_text(urdf(collision='<mesh filename="elsewhere.obj"/>') + "\n")
    with pytest.raises(SpecError, match=r"elsewhere\.obj not found"):
        spec_with(path)


@pytest.mark.parametrize(
    ("vertex", "fragment"),
    [
        ("v nan nan nan", "line 3 'v nan nan nan' is not a vertex of three finite numbers"),
        ("v inf 0 0", "'v inf 0 0' is not a vertex"),
        ("v 0 -Infinity 0", "is not a vertex"),
        ("v 0.1 0.2", "'v 0.1 0.2' is not a vertex"),
        ("v 0 0 x", "is not a vertex"),
        ("v 0 0 1e300", "within ±1,000,000"),
    ],
)
def test_a_collision_mesh_vertex_that_is_not_three_finite_numbers_is_refused(folder, vertex, fragment):
    (folder / "part.obj").write_text(OBJ.replace("v 0.03 0 0", vertex))
    path = folder / "thing.urdf"
    path.write_text(urdf())
    with pytest.raises(SpecError) as err:
        spec_with(path)
    assert (
        err.value.key == "object.urdf" and "mesh file part.obj" in err.value.message and fragment in err.value.message
    )


def test_a_collision_mesh_that_is_not_text_is_refused(folder):
    (folder / "part.obj").write_bytes(OBJ.encode() + b"# caf\xe9\n")
    path = folder / "thing.urdf"
    path.write_text(urdf())
    with pytest.raises(SpecError, match=r"object\.urdf: .*part\.obj: cannot be read as text"):
        spec_with(path)


@pytest.mark.parametrize(
    ("inertial", "fragment"),
    [
        ('<mass value="nan"/>', "<mass> value='nan' is not finite"),
        ('<mass value="0"/>', "<mass> value='0' is not positive"),
        ('<mass value="-1"/>', "is not positive"),
        ('<mass value="heavy"/>', "is not a number"),
        ('<mass value="0.1"/><inertia ixx="inf" iyy="1" izz="1"/>', "<inertia> ixx='inf' is not finite"),
        ('<mass value="0.1"/><inertia ixx="1" iyy="-1" izz="1"/>', "<inertia> iyy='-1' is negative"),
        ('<mass value="0.1"/><inertia ixx="1" iyy="1" izz="0" ixy="nan"/>', "ixy='nan' is not finite"),
    ],
)
def test_a_mass_or_inertia_that_is_not_finite_or_is_not_positive_is_refused(folder, inertial, fragment):
    path = folder / "thing.urdf"
    path.write_text(urdf().replace('<mass value="0.1"/>', inertial))
    with pytest.raises(SpecError) as err:
        spec_with(path)
    assert err.value.key == "object.urdf" and fragment in err.value.message


@pytest.mark.parametrize("role", ["collision", "visual"])
def test_a_huge_mesh_is_refused_by_its_size_without_reading_it(folder, role):
    import os
    import time

    from dgrasp.spec.urdf_check import MAX_MESH_BYTES

    huge = folder / "huge.obj"
    huge.touch()
    os.truncate(huge, 3 * 1024**3)  # sparse: 3 GB, no newline
    path = folder / "thing.urdf"
    path.write_text(urdf(**{role: '<mesh filename="huge.obj"/>'}))
    start = time.perf_counter()
    with pytest.raises(SpecError) as err:
        spec_with(path)
    assert time.perf_counter() - start < 1.0
    assert f"mesh file huge.obj is 3221225472 bytes; a mesh is at most {MAX_MESH_BYTES} bytes" in err.value.message


@pytest.mark.sim  # reads pybullet_data's files (no simulator)
def test_every_pybullet_data_object_mesh_passes_but_random_urdf_168_whose_vertices_are_nan():
    """MAX_MESH_BYTES leaves room: the largest pybullet_data object mesh (duck.obj, 233 kB) is far below it."""
    import importlib.util
    from pathlib import Path

    from dgrasp.spec.urdf_check import MAX_MESH_BYTES

    data = Path(importlib.util.find_spec("pybullet_data").origin).parent
    assert max(p.stat().st_size for p in [data / "duck.obj", *data.glob("random_urdfs/*/*.obj")]) < MAX_MESH_BYTES / 20
    validate_spec({"object": {"shape": "mesh", "urdf": "duck_vhacd.urdf"}}, "spec.yaml")
    refused = []
    for index in range(1000):
        try:
            validate_spec({"object": {"shape": "random_urdf", "index": index}}, "spec.yaml")
        except SpecError as exc:
            assert exc.key == "object.index" and "168.obj: line 5 'v nan nan nan'" in exc.message
            refused.append(index)
    assert refused == [168]
