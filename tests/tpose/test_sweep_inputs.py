"""sweep-tpose's y values and the auto table's: every combination that would give a table dgrasp refuses (fewer
than 2 points, a repeated y) is refused before anything is written, naming the option or the key."""

import numpy as np
import pytest
from typer.testing import CliRunner

from dgrasp.cli.app import app
from dgrasp.spec import SpecError, load_spec, with_overrides
from dgrasp.tpose import sweep
from tests.cli.test_cli import assert_bad_input
from tests.conftest import EXPERIMENTS

runner = CliRunner()
TPOSE = EXPERIMENTS / "tpose.yaml"


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--y-start", "0.2", "--y-end", "0.2"], "--y-start and --y-end are both 0.2"),
        (["--y-start", "-0.35", "--y-end", "-0.35", "--points", "2"], "both -0.35"),
        (["--y-start", "0.1", "--y-end", "0.1000000000000001", "--points", "10"], "repeat y values"),
        (["--y-start", "0.4", "--y-end", "0.39999999999999997", "--points", "3"], "repeat y values"),
        (["--points", "1"], "--points"),
        (["--points", "0"], "--points"),
        (["--y-start", "nan"], "--y-start"),
    ],
)
def test_a_sweep_that_would_give_an_unusable_table_is_refused_before_anything_is_written(tmp_path, args, fragment):
    out = tmp_path / "out"
    result = runner.invoke(app, ["sweep-tpose", str(TPOSE), *args, "--out", str(out)])
    assert_bad_input(result, fragment)
    assert not out.exists()


@pytest.mark.parametrize(
    ("start", "end", "points"), [(0.4, -0.4, 81), (-0.1, 0.3, 2), (0.7, 0.69999, 3), (0, 1e-6, 101)]
)
def test_the_values_it_accepts_pass_the_table_check_of_y(start, end, points):
    spec = with_overrides(load_spec(TPOSE), ["scene.table_y=[-0.8, 0.8]"])
    ys = sweep.y_values(points, start, end, spec)
    steps = np.diff(ys)
    assert len(ys) == points and ((steps > 0).all() or (steps < 0).all())
    assert ys[0] == start and ys[-1] == pytest.approx(end, abs=1e-15)


@pytest.mark.parametrize("table_y", ["[0.75, 0.95]", "[0.702, 1.0]"])
@pytest.mark.parametrize("command", ["validate", "evaluate"])
def test_a_table_that_leaves_the_auto_table_fewer_than_two_points_is_refused_by_its_key(tmp_path, table_y, command):
    """Beyond the auto table's y range (0.7 to -0.7 m) or overlapping it by less than a step: no table to build."""
    sets = [f"scene.table_y={table_y}", "arm.pregrasp=[0.6, 0.85]", "path.start_y=0.85"]
    out = ["--out", str(tmp_path / "out")] if command == "evaluate" else []
    result = runner.invoke(app, [command, str(TPOSE), *(a for s in sets for a in ("--set", s)), *out])
    assert_bad_input(result, "spec 'tpose': scene.table_y:", "a table needs 2")
    assert not (tmp_path / "out").exists()
    with pytest.raises(SpecError, match=r"scene\.table_y"):
        sweep.auto_ys(with_overrides(load_spec(TPOSE), sets))


def test_the_auto_table_of_the_default_table_is_unchanged():
    ys = sweep.auto_ys(load_spec(TPOSE))
    assert len(ys) == 141 and ys[0] == 0.7 and ys[-1] == -0.7
