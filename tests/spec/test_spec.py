import math

import pytest

from dgrasp.spec import (
    ExperimentSpec,
    SpecError,
    apply_override,
    load_spec,
    parse_yaml,
    spec_to_yaml,
    validate_spec,
    with_overrides,
)
from dgrasp.spec.grid import grid_points
from tests.conftest import EXPERIMENTS


@pytest.mark.parametrize("name", ["linear", "circular", "sinusoidal", "tpose", "smoke"])
def test_shipped_specs_load(name):
    spec = load_spec(EXPERIMENTS / f"{name}.yaml")
    assert spec.name == name


def test_defaults_are_the_papers_phase_one_setup():
    spec = ExperimentSpec()
    assert spec.robot == "panda"
    assert (spec.path.type, spec.path.x, spec.path.y0, spec.path.direction) == ("linear", 0.6, 0.4, -1)
    assert spec.path.speed == 0.1
    assert spec.object.size == 0.05
    assert spec.arm.hover == 0.5
    assert (spec.planner.horizon, spec.planner.dt) == (30.0, 0.01)


@pytest.mark.parametrize(
    ("text", "key", "fragment"),
    [
        ("colour: red", "colour", "unknown key"),
        ("path: {speedd: 0.1}", "path.speedd", "unknown key"),
        ("path: {type: linaer}", "path.type", "unknown path type 'linaer'"),
        ("path: {speed: -0.1}", "path.speed", "greater than or equal to 0.0001"),
        ("path: {speed: .nan}", "path.speed", "finite"),
        ("predictor: {lam: 1.5}", "predictor.lam", "less than or equal to 1"),
        ("path: {speed: fast}", "path.speed", "valid number"),
        ("path: {speed: '0.1'}", "path.speed", "valid number"),
        ("predictor: {degree: 1.5}", "predictor.degree", "integer 0–4"),
        ("predictor: {omega: fast}", "predictor.omega", ""),
        ("predictor: {omega: -1}", "predictor.omega", ""),
        ("planner: {k: 0}", "planner.k", "greater than or equal to 1"),
        ("path: {type: circular, radius: -1}", "path.radius", "greater than"),
        ("path: {type: circular, center: [0.6]}", "path.center", ""),
        ("path: {x: 1.2}", "path.x", "outside the table"),
        ("path: {type: circular, center: [0.9, 0.0], radius: 0.2}", "path.center", "outside the table"),
        ("gripper: {max_opening: 0.04}", "gripper.max_opening", "must exceed object.size"),
        ("observer: {type: lidar}", "observer.type", "'ground_truth' or 'camera'"),
    ],
)
def test_bad_values_name_the_file_and_key(write_spec, text, key, fragment):
    path = write_spec(text)
    with pytest.raises(SpecError) as info:
        load_spec(path)
    err = info.value
    assert err.key == key
    assert fragment in err.message
    assert str(path) in str(err)
    assert "\n" not in str(err)


@pytest.mark.parametrize(
    ("text", "key", "fragment"),
    [
        ("path: {profile: {type: step, at: 0.8, to: 0}}", "path.profile.to", "stop the object for good"),
        ("path: {profile: {type: ramp, to: 0}}", "path.profile.to", "stop the object for good"),
        ("path: {profile: {type: segments, end_factor: 0}}", "path.profile.end_factor", "for good"),
        ("path: {profile: {type: step, to: -0.1}}", "path.profile.to", "negative"),
        ("path: {profile: {type: step, to: .inf}}", "path.profile.to", "finite"),
        ("path: {profile: {type: modulated, amplitude: 1.2}}", "path.profile.amplitude", "negative"),
        ("path: {profile: {type: step, at: 41, to: 0.3}}", "path.profile.at", "after sim.max_sim_s"),
        ("sim: {max_sim_s: 5}\npath: {profile: {type: step, at: [0.3, 6], to: 0.3}}", "path.profile.at", "max_sim_s"),
        ("path: {profile: {type: stop_and_go, run_s: 50}}", "path.profile.run_s", "after sim.max_sim_s"),
        ("path: {profile: {type: stop_and_go, stop_s: 0}}", "path.profile.stop_s", "greater than 0"),
        ("path: {profile: {type: random, low: 0.3, high: 0.1}}", "path.profile.low", "must not exceed"),
        ("path: {profile: {type: random, low: 0, high: 0.1}}", "path.profile.low", "for good"),
        ("path: {profile: {type: step, at: [1.5, 0.3]}}", "path.profile.at", "low <= high"),
        ("path: {profile: {type: stepp}}", "path.profile.type", "unknown profile type 'stepp'"),
        ("path: {profile: {at: 1}}", "path.profile.type", "missing"),
        ("path: {profile: {type: step, speed: 1}}", "path.profile.speed", "unknown key; allowed: type, at, to"),
        ("predictor: {lam: 0.98, memory_s: 1}", "predictor.memory_s", "not both"),
        ("predictor: {detector: kalman}", "predictor.detector", "unknown detector"),
        ("path: {angle: 30, pose: {distance: 0.5}}", "path.angle", "not both"),
        ("path: {angle: 30, direction: 1}", "path.direction", "drop direction"),
        ("path: {angle: 30, start_y: 0.1}", "path.start_y", "start_distance upstream"),
        ("path: {pose: {distance: [0.7, 0.3]}}", "path.pose.distance", "low <= high"),
        ("path: {pose: {distance: 0.5, angle: 90}, start_distance: 1}", "path.pose", "outside the table"),
        # a base that cannot be driven (issue 22)
        ("path: {type: static}\nbase: {velocity: [0.1, 0.0], start: [-0.2, 0.0]}", "base.velocity", "carrier"),
        ("path: {type: static}\nbase: {start: [0.3, 0.0]}", "base.start", "carrier"),
        ("base: {velocity: [0.0, 0.1]}", "base.velocity", "leave the scene"),
        ("base: {velocity: [0.2, 0.0], stop_at: 0.1}", "base.stop_at", "braking"),
        ("base: {velocity: [0.0, 0.1], wait: true}", "base.wait", "must stop"),
        ("base: {velocity: [0.0, 0.1], stop_at: 2}\npath: {pose: {distance: 0.5}}", "base.velocity", "path.pose"),
    ],
)
def test_bad_profiles_and_placements_name_the_key(write_spec, text, key, fragment):
    with pytest.raises(SpecError) as info:
        load_spec(write_spec(text))
    assert (info.value.key, fragment in info.value.message) == (key, True), str(info.value)
    assert "\n" not in str(info.value)


def test_profile_and_pose_keys_can_be_set_one_by_one():
    spec = with_overrides(
        ExperimentSpec(),
        ["path.profile.type=step", "path.profile.at=[0.3, 1.5]", "path.profile.to=0.3", "path.pose.distance=0.4"],
    )
    assert (spec.path.profile.type, spec.path.profile.at, spec.path.pose.distance) == ("step", (0.3, 1.5), 0.4)
    assert load_spec_text_roundtrip(spec) == spec


def load_spec_text_roundtrip(spec):
    return validate_spec(parse_yaml(spec_to_yaml(spec), "roundtrip"), "roundtrip")


def test_duplicate_key_is_an_error(write_spec):
    with pytest.raises(SpecError, match="line 3: duplicate key 'speed'"):
        load_spec(write_spec("path:\n  speed: 0.1\n  speed: 0.2\n"))


def test_unparseable_yaml_is_an_error(write_spec):
    with pytest.raises(SpecError, match="not valid YAML"):
        load_spec(write_spec("path: [0.1\n"))


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(SpecError, match="no such file"):
        load_spec(tmp_path / "absent.yaml")
    with pytest.raises(SpecError, match="is a directory"):
        load_spec(tmp_path)


def test_top_level_must_be_a_mapping(write_spec):
    with pytest.raises(SpecError, match="must be a mapping"):
        load_spec(write_spec("- 1\n- 2\n"))


def test_yaml_1_2_scalars():
    data = parse_yaml("a: 1e3\nb: no\nc: on\nd: true\ne: -2.5E-1\nf: .inf", "x")
    assert data["a"] == 1000.0 and isinstance(data["a"], float)
    assert data["b"] == "no" and data["c"] == "on"
    assert data["d"] is True
    assert data["e"] == -0.25
    assert math.isinf(data["f"])


def test_scientific_delta_is_a_number(write_spec):
    assert load_spec(write_spec("predictor: {delta: 1e4}")).predictor.delta == 1e4


def test_a_spec_with_no_keys_is_refused(write_spec):
    for text in ("", "# only a comment\n\n   # another\n", "---\n", "--- # c\n...\n", "null\n", "~", "{}\n"):
        with pytest.raises(SpecError, match="holds no keys") as err:
            load_spec(write_spec(text))
        assert err.value.source.endswith("spec.yaml") and "\n" not in str(err.value)


def test_overrides_are_typed_and_validated(write_spec):
    path = write_spec("path: {type: linear, speed: 0.1}")
    spec = load_spec(path, ["path.speed=0.3", "predictor.lam=0.98", "planner.k=16", "name=fast"])
    assert (spec.path.speed, spec.predictor.lam, spec.planner.k, spec.name) == (0.3, 0.98, 16, "fast")
    spec = load_spec(path, ["path.type=circular"])
    assert spec.path.type == "circular"


@pytest.mark.parametrize(
    ("assignment", "key", "fragment"),
    [
        ("path.sped=0.3", "path.sped", "unknown key"),
        ("colour.hue=1", "colour", "not a spec section"),
        ("seed.x=1", "seed", "a value, not a section"),
        ("robot.arm=1", "robot", "a value, not a section"),
        ("path.speed.x=1", "path.speed", "a value, not a section"),
        ("path.speed", "path.speed", "KEY=VALUE"),
        ("path.speed=abc", "path.speed", "valid number"),
        ("predictor.lam=1.5", "predictor.lam", "less than or equal to 1"),
    ],
)
def test_bad_overrides(write_spec, assignment, key, fragment):
    with pytest.raises(SpecError) as info:
        load_spec(write_spec("seed: 1"), [assignment])
    assert info.value.key == key
    assert fragment in info.value.message


def test_apply_override_does_not_mutate():
    data = {"path": {"speed": 0.1}}
    out = apply_override(data, "path.speed=0.2")
    assert data == {"path": {"speed": 0.1}} and out == {"path": {"speed": 0.2}}


def test_resolved_yaml_round_trips():
    spec = with_overrides(ExperimentSpec(), ["path.type=circular", "path.radius=0.12", "seed=5"])
    again = validate_spec(parse_yaml(spec_to_yaml(spec), "resolved"), "resolved")
    assert again == spec


def test_spec_is_frozen():
    spec = ExperimentSpec()
    with pytest.raises(Exception, match="frozen"):
        spec.seed = 3


HUGE = "1" + "0" * 300  # a 301-digit number


@pytest.mark.parametrize(
    ("assignment", "fragment"),
    [
        (
            f"predictor.delta={HUGE}.0",
            "predictor.delta: Input should be less than or equal to 1000000000000 (got 1e+300)",
        ),
        (f"path.speed={HUGE}.0", "path.start_distance: the path spans y in [0.375, 1.25e+299] m"),
        (f"seed={HUGE}", "seed: Input should be less than 4294967296 (got 1e+300)"),
        (f"seed=-{HUGE}{HUGE}", "seed: Input should be greater than or equal to 0 (got ≈-1e+601)"),
    ],
)
def test_a_refusal_shows_a_long_number_to_six_digits(assignment, fragment):
    """A value of 301 digits, typed or computed from one (a path spanning 1e299 m printed with :.3f), is not echoed
    in full; nor in a --grid source."""
    with pytest.raises(SpecError) as err:
        validate_spec(apply_override({}, assignment), "spec.yaml")
    assert fragment in str(err.value) and "0" * 20 not in str(err.value) and len(str(err.value)) < 200
    with pytest.raises(SpecError) as err:
        grid_points(validate_spec({}, "spec.yaml"), [f"{assignment},1"])
    assert str(err.value).startswith("--grid ") and "0" * 20 not in str(err.value)


@pytest.mark.parametrize(
    "text", ["tpose-1234567890123456789.csv", "/runs/12345678901234567890/a", "12345678901234567890.yaml"]
)
def test_digits_in_a_file_name_are_kept(text):
    assert (
        SpecError(text, "k", f"see {text}").message == f"see {text}" and str(SpecError(text, "", "x")) == f"{text}: x"
    )


@pytest.mark.parametrize(("delta", "ok"), [(1e-6, True), (1e12, True), (9.9e-7, False), (1.01e12, False)])
def test_predictor_delta_is_bounded(delta, ok):
    if ok:
        assert validate_spec({"predictor": {"delta": delta}}, "x").predictor.delta == delta
    else:
        with pytest.raises(SpecError, match=r"predictor\.delta"):
            validate_spec({"predictor": {"delta": delta}}, "x")
