"""plot and report on damaged copies of a real run folder: a CSV that cannot be used is one line naming it (exit
2), an empty one is a note, a corrupt spec.yaml or run.json is named as corrupt, an unwritable --out is one line."""

import csv
import shutil
import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dgrasp.cli.app import app
from tests.cli.test_cli import assert_bad_input
from tests.conftest import ROOT

runner = CliRunner()
RUN = ROOT / "results" / "camera-circular"  # a committed evaluate run: 25 trials, summary, examples, spec, run.json


def _rows(path: Path) -> list[list[str]]:
    with path.open(newline="") as f:
        return list(csv.reader(f))


def _write_rows(path: Path, rows: list[list[str]]) -> None:
    with path.open("w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(rows)


def _set_cell(path: Path, row: int, column: str, value: str) -> None:
    rows = _rows(path)
    rows[row][rows[0].index(column)] = value
    _write_rows(path, rows)


def _cut(path: Path, keep: float) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])


def _drop_last_row(path: Path) -> None:
    _write_rows(path, _rows(path)[:-1])


# how a file is damaged, and a fragment the one-line refusal must hold (each names the file too)
REFUSED = {
    "garbage text": ("trials.csv", lambda p: p.write_text('this is, not\n"a results file\n'), "not a readable CSV"),
    "prose": ("trials.csv", lambda p: p.write_text("hello world\nthis is prose\n"), "missing columns"),
    "binary": ("trials.csv", lambda p: p.write_bytes(bytes(range(256)) * 8), "binary data"),
    "latin-1 text": (
        "trials.csv",
        lambda p: p.write_bytes(p.read_bytes().replace(b"circular", b"circul\xe4r")),
        "UTF-8",
    ),
    "text in grasp_time": ("trials.csv", lambda p: _set_cell(p, 3, "grasp_time", "fast"), "column grasp_time"),
    "text in sim_s": ("trials.csv", lambda p: _set_cell(p, 7, "sim_s", "12.0s"), "line 8, column sim_s"),
    "a word for success": ("trials.csv", lambda p: _set_cell(p, 2, "success", "maybe"), "is not True or False"),
    "cut mid-line": ("trials.csv", lambda p: _cut(p, 0.6), "truncated"),
    "a short row": ("trials.csv", lambda p: _write_rows(p, [*_rows(p)[:5], _rows(p)[5][:-3]]), "fields"),
    "cut at a line end": ("trials.csv", _drop_last_row, "holds 24 trials but"),
    "a success turned failure": ("trials.csv", lambda p: _set_cell(p, 1, "success", "False"), "successes"),
    "empty": ("trials.csv", lambda p: p.write_bytes(b""), "holds 0 trials but"),
    "header only": ("trials.csv", lambda p: _write_rows(p, _rows(p)[:1]), "holds 0 trials but"),
    "summary text": ("summary.csv", lambda p: _set_cell(p, 1, "success_rate", "high"), "column success_rate"),
    "summary cut": ("summary.csv", lambda p: _cut(p, 0.5), "truncated"),
    "examples binary": ("examples.csv", lambda p: p.write_bytes(b"\x00\x01\x02\n"), "binary data"),
}


@pytest.fixture
def damaged(tmp_path):
    """A copy of RUN to damage."""
    folder = tmp_path / "run"
    shutil.copytree(RUN, folder)
    return folder


@pytest.mark.parametrize("command", ["plot", "report"])
@pytest.mark.parametrize("case", REFUSED)
def test_a_damaged_results_csv_is_one_line_naming_it(damaged, tmp_path, command, case):
    name, damage, fragment = REFUSED[case]
    damage(damaged / name)
    out = tmp_path / ("figures" if command == "plot" else "README.md")
    result = runner.invoke(app, [command, str(damaged), "--out", str(out)])
    assert_bad_input(result, str(damaged / "trials.csv" if "holds" in fragment else damaged / name), fragment)
    assert not out.exists()


def test_an_empty_csv_beside_usable_ones_is_noted_and_left_out(damaged, tmp_path):
    (damaged / "examples.csv").write_text("point,trial,kind,x,y,feasible\n")
    result = runner.invoke(app, ["report", str(damaged), "--out", str(tmp_path / "README.md")])
    assert result.exit_code == 0, result.output
    assert f"{damaged / 'examples.csv'}: a header and no rows; left out" in result.stderr
    assert (tmp_path / "README.md").is_file()


def test_a_folder_whose_only_table_is_empty_is_noted_then_refused(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "trials.csv").write_text((RUN / "trials.csv").read_text().splitlines()[0] + "\n")
    result = runner.invoke(app, ["plot", str(folder), "--out", str(tmp_path / "figures")])
    assert result.exit_code == 2
    assert f"{folder / 'trials.csv'}: a header and no rows; left out" in result.stderr
    assert f"{folder}: no results" in result.stderr


CORRUPT = {
    "spec.yaml": {
        "bad YAML": b"name: [unclosed\n  x: {\n",
        "binary": bytes(range(256)),
        "a list": b"- 1\n- 2\n",
        "empty": b"",
    },
    "run.json": {
        "bad JSON": b'{"command": "evaluate", "argv": [',
        "binary": b"\x00\xff" * 40,
        "a list": b"[1, 2]\n",
        "deep": b"[" * 100_000,
    },
}


@pytest.mark.parametrize(("name", "case"), [(n, c) for n, cases in CORRUPT.items() for c in cases])
def test_a_corrupt_spec_or_run_json_is_named_corrupt_not_not_recorded(damaged, tmp_path, name, case):
    (damaged / name).write_bytes(CORRUPT[name][case])
    out = tmp_path / "README.md"
    result = runner.invoke(app, ["report", str(damaged), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert f"{damaged / name}: corrupt (" in result.stderr
    row = [line for line in out.read_text().splitlines() if line.startswith("| run |")][1]  # [0]: the header
    assert f"{name} corrupt" in row and "not recorded" not in row


def test_plot_names_a_corrupt_spec_and_run_json(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    shutil.copy(RUN / "summary.csv", folder)  # one table: the fewest figures to draw
    (folder / "spec.yaml").write_bytes(CORRUPT["spec.yaml"]["bad YAML"])
    (folder / "run.json").write_bytes(CORRUPT["run.json"]["bad JSON"])
    result = runner.invoke(app, ["plot", str(folder), "--out", str(tmp_path / "figures")])
    assert result.exit_code == 0, result.output
    for name in CORRUPT:
        assert f"{folder / name}: corrupt (" in result.stderr


@pytest.fixture
def read_only(tmp_path):
    """A read-only tmpfs folder (root writes through chmod, not through a read-only mount)."""
    folder = tmp_path / "ro"
    folder.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(folder)], check=True)
    yield folder
    subprocess.run(["umount", str(folder)], check=True)


@pytest.mark.parametrize("command", ["report", "plot"])
@pytest.mark.parametrize("where", ["in it", "below it"])
def test_an_out_on_a_read_only_folder_is_one_line(read_only, command, where):
    out = read_only / ("sub/" if where == "below it" else "") / ("README.md" if command == "report" else "figures")
    result = runner.invoke(app, [command, str(RUN), "--out", str(out)])
    assert_bad_input(result, f"--out {out}", f"{read_only} is not writable")
