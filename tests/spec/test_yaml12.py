"""Specs, --set, --grid and studies.yaml are read as YAML 1.2 (core schema): no YAML 1.1 reading changes a value."""

import math

import pytest

from dgrasp.errors import InputError
from dgrasp.spec import SpecError, apply_override, load_spec, parse_yaml, spec_to_yaml, validate_spec
from dgrasp.spec.grid import grid_points


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("0o17", 15),  # YAML 1.2 octal (a string in YAML 1.1)
        ("-0o17", "-0o17"),  # the core schema has no signed octal
        ("0x2A", 42),
        ("+12", 12),
        ("-0", 0),
        ("12.50", 12.5),
        ("6.02e23", 6.02e23),
        ("0b101", "0b101"),  # YAML 1.1 binary: a string in 1.2
        ("2_500", "2_500"),  # YAML 1.1 underscores
        ("2:15", "2:15"),  # YAML 1.1 sexagesimal (135 in 1.1)
        ("3:07:30.5", "3:07:30.5"),
        ("1999-02-28", "1999-02-28"),  # YAML 1.1 timestamp
        ("Yes", "Yes"),
        ("OFF", "OFF"),
        ("y", "y"),
        ("NULL", None),
        ("=", "="),
    ],
)
def test_scalars_read_as_yaml_1_2(text, value):
    got = parse_yaml(f"k: {text}", "x")["k"]
    assert got == value and type(got) is type(value)


def test_merge_keys_are_plain_keys():
    assert parse_yaml("<<: {a: 1}", "x") == {"<<": {"a": 1}}


@pytest.mark.parametrize(("text", "key"), [("seed: 0644", "seed"), ("path:\n  center: [0.6, -09]", "path.center")])
def test_a_leading_zero_is_refused_with_its_key(write_spec, text, key):
    with pytest.raises(SpecError) as err:
        load_spec(write_spec(text))
    assert err.value.key == key and "leading zero" in err.value.message


def test_a_leading_zero_in_set_and_grid_names_the_key(write_spec):
    with pytest.raises(SpecError) as err:
        apply_override({}, "planner.k=012")
    assert (err.value.key, err.value.source) == ("planner.k", "--set planner.k=012")
    assert "octal 10" in err.value.message and "as 12" in err.value.message
    spec = load_spec(write_spec("name: g"))
    with pytest.raises(SpecError) as err:
        grid_points(spec, ["planner.k=4,0016"])
    assert err.value.key == "planner.k"


@pytest.mark.parametrize(
    ("assignment", "key"), [("planner.k=1_6", "planner.k"), ("sim.max_sim_s=0:45", "sim.max_sim_s")]
)
def test_yaml_1_1_numbers_are_refused_where_a_number_is_wanted(assignment, key):
    with pytest.raises(SpecError) as err:
        validate_spec(apply_override({}, assignment), "--set")
    assert err.value.key == key


@pytest.mark.parametrize("name", ["0o7", "0x1F", "1e5", "2001-01-01", "yes", "null", "1_0", "0.5", "1.5e3"])
def test_resolved_spec_round_trips_strings_that_look_like_other_types(name):
    spec = validate_spec({"name": name}, "x")
    text = spec_to_yaml(spec)
    assert validate_spec(parse_yaml(text, "resolved"), "resolved") == spec


def test_studies_yaml_is_read_as_yaml_1_2(tmp_path):
    from dgrasp.reproduce import read_studies

    path = tmp_path / "studies.yaml"
    path.write_text("sweeps: []\nstudies:\n  - {spec: linear.yaml, out: a, trials: 025, tier: paper}\n")
    with pytest.raises(InputError, match=r"studies\.yaml: studies\[0\]\.trials: 025: an integer with a leading zero"):
        read_studies(path)
    assert math.isinf(parse_yaml("a: -.Inf", "x")["a"])


TAGGED = ["!!int 0b11", '!!int "1:30"', '!!int ""', "!!float 1:30", "!!float 1_0.5", "!!int 1_000", "!local 3", "! 3"]


@pytest.mark.parametrize("value", [*TAGGED, "!!set {a, b}", "!!map {a: 1}", "&x !!str a"])
def test_an_explicit_tag_is_refused_with_its_key(write_spec, value):
    with pytest.raises(SpecError) as err:
        load_spec(write_spec(f"name: tags\npath:\n  center: [0.6, {value}]\n"))
    assert err.value.key == "path.center" and err.value.message.startswith("item 1: explicit YAML tag ")


@pytest.mark.parametrize("value", TAGGED)
def test_an_explicit_tag_through_the_command_line_is_one_line(tmp_path, value):
    from typer.testing import CliRunner

    from dgrasp.cli.app import app
    from tests.conftest import EXPERIMENTS

    spec = tmp_path / "tagged.yaml"
    spec.write_text(f"name: tagged\nseed: {value}\n")
    smoke = str(EXPERIMENTS / "smoke.yaml")
    out = ["--out", str(tmp_path / "out")]
    for args, source in [
        (["validate", str(spec)], "tagged.yaml: seed: "),
        (["validate", smoke, "--set", f"seed={value}"], f"--set seed={value}: seed: "),
        (["evaluate", smoke, "--dry-run", *out, "--grid", f"seed={value},1"], "seed: explicit YAML tag"),
    ]:
        result = CliRunner().invoke(app, args)
        lines = result.stderr.strip().splitlines()
        assert result.exit_code == 2 and len(lines) == 1, result.output
        assert source in lines[0] and "explicit YAML tag" in lines[0] and "Traceback" not in result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tagged.yaml"]


def test_an_explicit_tag_in_studies_yaml_is_one_line(tmp_path):
    from dgrasp.reproduce import read_studies

    path = tmp_path / "studies.yaml"
    path.write_text('sweeps: []\nstudies:\n  - {spec: linear.yaml, out: a, trials: !!int "", tier: paper}\n')
    with pytest.raises(InputError, match=r"studies\.yaml: studies\[0\]\.trials: explicit YAML tag !!int"):
        read_studies(path)
