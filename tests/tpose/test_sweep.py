"""The t_pose sweep and the tables the planner reads."""

import hashlib
import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from dgrasp.cli.app import app
from dgrasp.spec import SpecError, load_spec, with_overrides
from dgrasp.tpose import cache, sweep
from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim
runner = CliRunner()
TPOSE = str(EXPERIMENTS / "tpose.yaml")
WALL = list(sweep.WALL_CLOCK_COLUMNS)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    result = runner.invoke(app, ["sweep-tpose", TPOSE, "--points", "5", "--out", str(out), "--workers", "1"])
    assert result.exit_code == 0, result.output
    return out, result


def test_sweep_writes_the_contract_columns(swept):
    out, result = swept
    frame = pd.read_csv(out / "tpose.csv")
    for col in [
        "iteration",
        "y",
        "t_pose_estimate",
        "t_pose_actual",
        "offset",
        "ik_time_wall",
        "ik_time_sim",
        "reachable",
    ]:
        assert col in frame.columns
    assert list(frame["iteration"]) == [0, 1, 2, 3, 4]
    assert np.allclose(frame["y"], [0.4, 0.2, 0.0, -0.2, -0.4])
    assert frame["reachable"].all()
    assert (frame["offset"].abs() <= 0.01).all()
    assert np.allclose(frame["offset"], frame["t_pose_actual"] - frame["t_pose_estimate"])
    assert "t_pose actual" in result.output and "offset" in result.output
    recorded = json.loads((out / "tpose.json").read_text())
    assert recorded.pop(cache.DIGEST) == hashlib.sha256((out / "tpose.csv").read_bytes()).hexdigest()
    assert recorded == sweep.table_key(load_spec(TPOSE))


def test_a_rerun_gives_identical_values_except_wall_clock(swept, tmp_path):
    out, _ = swept
    runner.invoke(app, ["sweep-tpose", TPOSE, "--points", "5", "--out", str(tmp_path), "--workers", "2"])
    a, b = pd.read_csv(out / "tpose.csv"), pd.read_csv(tmp_path / "tpose.csv")
    pd.testing.assert_frame_equal(a.drop(columns=WALL), b.drop(columns=WALL))


def test_other_ranges_work(tmp_path):
    result = runner.invoke(
        app,
        [
            "sweep-tpose",
            TPOSE,
            "--points",
            "3",
            "--y-start",
            "0.3",
            "--y-end",
            "-0.3",
            "--out",
            str(tmp_path),
            "--workers",
            "1",
        ],
    )
    assert result.exit_code == 0, result.output
    assert np.allclose(pd.read_csv(tmp_path / "tpose.csv")["y"], [0.3, 0.0, -0.3])


def test_a_range_off_the_table_is_refused(tmp_path):
    result = runner.invoke(app, ["sweep-tpose", TPOSE, "--y-start", "2.0", "--out", str(tmp_path / "x")])
    assert result.exit_code == 2 and "--y-start" in result.stderr
    assert not (tmp_path / "x").exists()


def test_a_table_given_by_path_is_checked_against_the_spec(swept):
    out, _ = swept
    spec = with_overrides(load_spec(TPOSE), [f"planner.tpose_table={out / 'tpose.csv'}"])
    table = cache.line_table(spec)
    assert table(0.1) == pytest.approx(np.interp(0.1, [0.0, 0.2], table([0.0, 0.2])))
    assert np.isnan(table(0.45))  # outside the measured range: unreachable, never extrapolated
    other = with_overrides(spec, ["arm.hover=0.3"])
    with pytest.raises(SpecError, match=r"built for another setting.*hover"):
        cache.line_table(other)
    fetch = with_overrides(spec, ["robot=fetch"])
    with pytest.raises(SpecError, match="robot"):
        cache.line_table(fetch)


def test_the_table_sweep_tpose_writes_loads_as_a_planner_table(swept):
    out, _ = swept
    spec = load_spec(TPOSE)
    table = cache.load_table(out / "tpose.csv", sweep.table_key(spec), spec.scene.table_y)
    assert np.allclose(table.y, [-0.4, -0.2, 0.0, 0.2, 0.4]) and np.isfinite(table.t_pose).all()  # sorted by y


def test_a_sweep_that_measures_an_unusable_table_writes_no_table_and_says_why(tmp_path):
    """Every point out of reach: dgrasp's table check refuses that table, so sweep-tpose does not write it."""
    out = tmp_path / "far"
    args = ["--set", "scene.table_y=[-2, 2]", "--y-start", "1.9", "--y-end", "1.8", "--points", "2", "--workers", "1"]
    result = runner.invoke(app, ["sweep-tpose", TPOSE, *args, "--out", str(out)])
    assert result.exit_code == 1
    assert result.stderr.strip().splitlines() == [
        f"dgrasp sweep-tpose: {out / 'tpose.csv'}: not written: the measured table fails dgrasp's check (no point is "
        f"reachable); see {out / 'run.json'}"
    ]
    assert not (out / "tpose.csv").exists() and not (out / "tpose.json").exists()
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "failed" and "no point is reachable" in info["error"]
