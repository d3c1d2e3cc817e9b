"""`--grid`: value lists (with list values), equal values and equal settings refused, path.type switches, and
the ceiling on a batch's settings, counted before any value is read."""

import time

import pytest

from dgrasp.spec import SpecError, grid, load_spec
from dgrasp.spec.grid import grid_points, split_values
from tests.conftest import EXPERIMENTS

SMOKE = load_spec(EXPERIMENTS / "smoke.yaml")


@pytest.mark.parametrize(
    ("raw", "parts"),
    [
        ("0.1,0.2", ["0.1", "0.2"]),
        ("[0,1];[1,1]", ["[0,1]", "[1,1]"]),
        ("[0,1],[1,1]", ["[0,1]", "[1,1]"]),
        ("'a,b',c", ["'a,b'", "c"]),
        ("{x: 1, y: 2};3", ["{x: 1, y: 2}", "3"]),
    ],
)
def test_values_split_at_top_level_separators(raw, parts):
    assert split_values(raw) == parts


@pytest.mark.parametrize("option", ["predictor.degree=[0,1];[1,1]", "predictor.degree=[0,1],[1,1]"])
def test_list_values(option):
    points = grid_points(SMOKE, [option])
    assert [p.spec.predictor.degree for p in points] == [(0, 1), (1, 1)]
    assert [p.values for p in points] == [{"predictor.degree": [0, 1]}, {"predictor.degree": [1, 1]}]


@pytest.mark.parametrize("values", ["0.2,0.2", "0.2,2e-1", "1,1.0", "[0,1];[0,1]", "[0,1];[0.0,1e0]"])
def test_equal_values_are_refused(values):
    key = "predictor.degree" if "[" in values else "path.speed"
    with pytest.raises(SpecError, match="are the same value"):
        grid_points(SMOKE, [f"{key}={values}"])


def test_points_that_resolve_to_the_same_setting_are_refused(monkeypatch):
    """The backstop behind the value check: two points whose resolved specs are equal (one row, trials run twice)."""
    monkeypatch.setattr(grid, "_canonical", lambda v: object())  # no two values look equal
    with pytest.raises(SpecError, match=r"path\.speed=0\.2 and path\.speed=0\.2 are the same setting"):
        grid_points(SMOKE, ["path.speed=0.2,2e-1"])


def test_the_trials_per_setting_is_not_a_grid_key():
    with pytest.raises(SpecError, match=r"evaluate\.trials: cannot be a grid key; use --trials"):
        grid_points(SMOKE, ["evaluate.trials=1,2"])


def test_a_grid_over_path_type_switches_the_path_model():
    points = grid_points(SMOKE, ["path.type=linear,sinusoidal,circular"])
    assert [p.spec.path.type for p in points] == ["linear", "sinusoidal", "circular"]
    assert points[1].spec.path.start_distance == SMOKE.path.start_distance  # shared keys are kept
    assert points[2].spec.path.speed == SMOKE.path.speed
    assert len({p.config_hash for p in points}) == 3


@pytest.mark.parametrize("option", ["path.speed", "path.speed=", "path.speed=0.1,,0.2", "=0.1"])
def test_malformed_grid_options(option):
    with pytest.raises(SpecError):
        grid_points(SMOKE, [option])


def test_paired_keys_vary_together():
    """`K1,K2=A1,A2;B1,B2`: one point per ';' (not the 2 x 2 cross product), crossed with the other axes."""
    points = grid_points(SMOKE, ["path.direction,arm.pregrasp=-1,[0.6,0.1];1,[0.6,-0.1]", "path.speed=0.1,0.2"])
    assert [(p.spec.path.direction, p.spec.arm.pregrasp, p.spec.path.speed) for p in points] == [
        (-1, (0.6, 0.1), 0.1),
        (-1, (0.6, 0.1), 0.2),
        (1, (0.6, -0.1), 0.1),
        (1, (0.6, -0.1), 0.2),
    ]
    assert points[0].values == {"path.direction": -1, "arm.pregrasp": [0.6, 0.1], "path.speed": 0.1}
    assert points[0].label() == "path.direction=-1 arm.pregrasp=[0.6, 0.1] path.speed=0.1"


@pytest.mark.parametrize(
    ("option", "message"),
    [
        ("path.direction,arm.pregrasp=-1,[0.6,0.1];1", "expected one value per key, 2 comma-separated"),
        ("path.direction,arm.pregrasp=-1,[0.6,0.1],3", "expected one value per key"),
        ("predictor.lam,path.speed=,0.1;0.98,0.2", "expected one value per key"),
        ("path.direction,path.direction=1,1;-1,-1", "given twice"),
        ("path.direction,arm.pregrasp=1,[0.6,0];1.0,[0.6,0.0]", "are the same point"),
        ("path.speed,evaluate.trials=0.1,2", "cannot be a grid key"),
        ("path.direction,=1,2", "expected KEY=V1,V2"),
    ],
)
def test_malformed_paired_keys(option, message):
    with pytest.raises(SpecError, match=message):
        grid_points(SMOKE, [option])


def test_a_paired_key_given_on_another_axis_is_refused():
    with pytest.raises(SpecError, match="given twice"):
        grid_points(SMOKE, ["path.speed=0.1,0.2", "path.direction,path.speed=1,0.1;-1,0.2"])


def test_a_grid_past_the_ceiling_is_refused_at_once_naming_its_size():
    values = ",".join(str(i) for i in range(1000))
    start = time.perf_counter()
    with pytest.raises(SpecError, match=r"1,000 × 1,000 = 1,000,000 settings; one batch holds at most 10,000"):
        grid_points(SMOKE, [f"seed={values}", f"path.speed={','.join(f'0.{i:04d}' for i in range(1, 1001))}"])
    assert time.perf_counter() - start < 0.5  # nothing was parsed or validated


def test_the_ceiling_itself_is_a_batch():
    assert grid.check_grid_size(["seed=" + ",".join(str(i) for i in range(grid.MAX_SETTINGS))]) == grid.MAX_SETTINGS
    with pytest.raises(SpecError, match="10,001 settings"):
        grid.check_grid_size(["seed=" + ",".join(str(i) for i in range(grid.MAX_SETTINGS + 1))])


def test_equal_values_are_found_in_linear_time():
    values = [f"{0.05 + i * 1e-5:.5f}" for i in range(5000)]
    start = time.perf_counter()
    _, points = grid.parse_axis("path.speed=" + ",".join(values), [])
    assert len(points) == 5000 and time.perf_counter() - start < 2.0
    with pytest.raises(SpecError, match=r"0\.05000 and 5e-2 are the same value"):
        grid.parse_axis("path.speed=" + ",".join([*values, "5e-2"]), [])


def test_the_ceiling_holds_before_a_grid_completes_the_spec(tmp_path):
    """A spec complete only with a grid key (random_urdf needs object.index) is refused by its grid's size before
    any value of the grid is read to complete it."""
    spec = tmp_path / "objects.yaml"
    spec.write_text("name: objects\nobject:\n  shape: random_urdf\n")
    indices = ",".join(str(i) for i in range(20_000))
    start = time.perf_counter()
    with pytest.raises(SpecError, match="20,000 × 2 = 40,000 settings"):
        grid.load_for_grid(spec, [], [f"object.index={indices}", "seed=1,2"])
    assert time.perf_counter() - start < 0.5
