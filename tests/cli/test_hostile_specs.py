"""Specs and values a hostile user types, through the command line (in this process, from the folder a user would
type them in; these are refusals before any process or file matters): one line naming the file and the key,
exit 2, nothing written."""

import contextlib
from dataclasses import dataclass

import pytest
from typer.testing import CliRunner

from dgrasp.cli.app import app
from tests.conftest import EXPERIMENTS

SMOKE = str(EXPERIMENTS / "smoke.yaml")


@dataclass(frozen=True)
class Ran:
    returncode: int
    stdout: str
    stderr: str


def run(*args, cwd):
    with contextlib.chdir(cwd):
        result = CliRunner().invoke(app, [str(a) for a in args])
    return Ran(result.exit_code, result.stdout, result.stderr)


def assert_refused(result, *fragments):
    assert result.returncode == 2, result.stderr + result.stdout
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


@pytest.mark.parametrize("text", ["", "# nothing but a comment\n#\n", "---\n", "null\n"])
@pytest.mark.parametrize("command", ["validate", "evaluate", "trace", "sweep-tpose"])
def test_a_spec_with_no_keys_is_refused(tmp_path, text, command):
    spec = tmp_path / "blank.yaml"
    spec.write_text(text)
    out = [] if command == "validate" else ["--out", str(tmp_path / "out")]
    assert_refused(run(command, str(spec), *out, cwd=tmp_path), "blank.yaml", "holds no keys")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blank.yaml"]


def test_yaml_1_1_integers_are_refused_with_their_key(tmp_path):
    spec = tmp_path / "octal.yaml"
    spec.write_text("name: octal\nplanner:\n  k: 010\n")
    assert_refused(run("validate", str(spec), cwd=tmp_path), "octal.yaml", "planner.k", "leading zero")
    assert_refused(run("validate", SMOKE, "--set", "seed=0017", cwd=tmp_path), "--set seed=0017", "seed")
    assert_refused(run("validate", SMOKE, "--set", "planner.k=1_6", cwd=tmp_path), "planner.k", "1_6")


@pytest.mark.parametrize(
    ("grid", "sets", "key"),
    [
        ("path.speed=0.1,0.3", "path.speed=0.2", "path.speed"),
        ("path.direction,arm.pregrasp=-1,[0.7,0.3];1,[0.7,-0.3]", "arm.pregrasp=[0.6,0.1]", "arm.pregrasp"),
        ("predictor.lam=0.9,0.95", "predictor=", "predictor.lam"),
    ],
)
def test_a_key_given_by_grid_and_set_is_refused(tmp_path, grid, sets, key):
    result = run(
        "evaluate", SMOKE, "--grid", grid, "--set", sets, "--out", str(tmp_path / "o"), "--dry-run", cwd=tmp_path
    )
    assert_refused(result, f"--grid {grid}", key, f"--set {sets}")
    assert not (tmp_path / "o").exists()


@pytest.mark.sim  # the dry run checks the path's reach
def test_a_grid_key_the_spec_needs_completes_it(tmp_path):
    """object.shape random_urdf needs object.index: a grid over object.index gives it (no --set placeholder)."""
    args = [
        "--set",
        "object.shape=random_urdf",
        "--grid",
        "object.index=3,4",
        "--dry-run",
        "--out",
        str(tmp_path / "o"),
    ]
    result = run("evaluate", SMOKE, *args, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "object.index=3" in result.stdout and "object.index=4" in result.stdout


def test_an_object_urdf_that_is_not_a_urdf_is_refused_at_validate(tmp_path):
    page = tmp_path / "page.urdf"
    page.write_text("<html><body>404</body></html>")
    result = run("validate", SMOKE, "--set", "object.shape=mesh", "--set", f"object.urdf={page}", cwd=tmp_path)
    assert_refused(result, "object.urdf", "page.urdf", "not <robot>")


@pytest.mark.sim
@pytest.mark.parametrize("command", ["validate", "evaluate", "sweep-tpose"])
def test_an_unreachable_pregrasp_is_refused_before_anything_runs(tmp_path, command):
    spec = tmp_path / "far.yaml"
    spec.write_text("name: far\narm:\n  pregrasp: [0.93, 0.74]\n  hover: 0.58\n")
    out = [] if command == "validate" else ["--out", str(tmp_path / "out")]
    extra = ["--dry-run"] if command == "evaluate" else []
    assert_refused(run(command, str(spec), *out, *extra, cwd=tmp_path), "far.yaml: arm.pregrasp: ", "out of the panda")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("assignments", "fragment"),
    [
        (
            ["predictor.delta=1e308"],
            "predictor.delta: Input should be less than or equal to 1000000000000 (got 1e+308)",
        ),
        (["observer.type=camera", "observer.eye=[0.6, 0, 1e300]"], "observer.eye: item 2: "),
    ],
)
def test_an_extreme_finite_value_is_the_only_line(tmp_path, assignments, fragment):
    """No numpy RuntimeWarning before the refusal (1e300 overflowed the camera check, 1e308 the RLS's P = δI)."""
    result = run("validate", SMOKE, *[a for s in assignments for a in ("--set", s)], cwd=tmp_path)
    assert_refused(result, fragment)
