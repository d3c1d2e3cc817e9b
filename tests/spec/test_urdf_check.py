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
