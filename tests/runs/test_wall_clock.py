"""The wall-clock columns, defined once per file (dgrasp.runs.tables.wall_clock_columns): they are the columns
that differ between identical runs, no more and no fewer, and the documents list exactly them."""

import re

import pandas as pd
import pytest
from typer.testing import CliRunner

from dgrasp.cli.app import app
from dgrasp.runs.tables import wall_clock_columns
from tests.conftest import EXPERIMENTS, ROOT

runner = CliRunner()
COMMITTED = {"trials.csv": "camera-circular", "summary.csv": "camera-circular", "tpose.csv": "tpose"}


@pytest.mark.parametrize("name", list(COMMITTED))
def test_each_files_wall_columns_are_its_columns_that_name_wall_time(name):
    """A committed run's file holds every declared column, and every column of it named for wall time is declared."""
    columns = pd.read_csv(ROOT / "results" / COMMITTED[name] / name, nrows=1).columns
    declared = set(wall_clock_columns()[name])
    assert declared <= set(columns)
    assert {c for c in columns if "wall" in c} == declared


@pytest.mark.parametrize("document", ["README.md", "docs/cli.md"])
def test_the_documents_name_exactly_the_wall_clock_columns(document):
    text = (ROOT / document).read_text()
    block = re.search(r"<!-- wall-clock-columns:start -->\n(.*?)<!-- wall-clock-columns:end -->", text, re.S)
    assert block, f"{document} lost its wall-clock-columns block"
    named = {f: set(re.findall(r"`([a-z_]+)`", cols)) for f, cols in re.findall(r"`([a-z]+\.csv)`: ([^;.]+)", block[1])}
    assert named == {f: set(c) for f, c in wall_clock_columns().items()}


def _differing(a, b) -> set[str]:
    return {c for c in a.columns if not a[c].equals(b[c])}


@pytest.mark.sim
def test_two_identical_runs_differ_in_exactly_the_wall_clock_columns(tmp_path):
    runs = []
    for i in range(2):
        out = tmp_path / f"run{i}"
        args = ["evaluate", str(EXPERIMENTS / "smoke.yaml"), "--trials", "2", "--workers", "1", "--out", str(out)]
        assert runner.invoke(app, args).exit_code == 0
        sweep = ["sweep-tpose", str(EXPERIMENTS / "tpose.yaml"), "--points", "2", "--workers", "1"]
        assert runner.invoke(app, [*sweep, "--out", str(out / "sweep")]).exit_code == 0
        runs.append(out)
    for name, where in (("trials.csv", "."), ("summary.csv", "."), ("tpose.csv", "sweep")):
        a, b = (pd.read_csv(run / where / name) for run in runs)
        assert _differing(a, b) == set(wall_clock_columns()[name]), name
