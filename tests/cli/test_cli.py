"""The command line: exit codes, one-line errors, nothing written on bad input."""

import os
import shutil
import socket
import time
from pathlib import Path

import pytest
from typer.main import get_command
from typer.testing import CliRunner

from dgrasp.cli.app import app
from dgrasp.runs import preflight
from dgrasp.runs.lock import RunLock
from tests.conftest import EXPERIMENTS, ROOT

runner = CliRunner()
SMOKE = str(EXPERIMENTS / "smoke.yaml")

BAD_SPECS = {
    "unknown key": ("colour: red\n", "colour"),
    "misspelled path type": ("path: {type: lineer}\n", "path.type"),
    "negative speed": ("path: {speed: -0.1}\n", "path.speed"),
    "NaN speed": ("path: {speed: .nan}\n", "path.speed"),
    "lambda 1.5": ("predictor: {lam: 1.5}\n", "predictor.lam"),
    "string for a number": ("planner: {k: many}\n", "planner.k"),
    "duplicate key": ("seed: 1\nseed: 2\n", "duplicate key 'seed'"),
    "unparseable YAML": ("path: {speed: [\n", "not valid YAML"),
    "a profile that stops for good": ("path: {profile: {type: step, at: 1, to: 0}}\n", "path.profile.to"),
    "a negative profile speed": ("path: {profile: {type: random, low: -0.1, high: 0.2}}\n", "path.profile.low"),
    "a change after the budget": ("path: {profile: {type: step, at: 45, to: 0.2}}\n", "path.profile.at"),
    "random low above high": ("path: {profile: {type: random, low: 0.3, high: 0.1}}\n", "path.profile.low"),
    "lam with memory_s": ("predictor: {lam: 0.98, memory_s: 1}\n", "predictor.memory_s"),
    "observer faster than physics": ("sim: {rate_hz: 60}\nobserver: {rate_hz: 120}\n", "observer.rate_hz"),
    "planning step of a nanosecond": ("planner: {dt: 1.0e-9}\n", "planner.dt"),
    "camera eye at its target": ("observer: {eye: [0.6, 0, 0.5], target: [0.6, 0, 0.5]}\n", "observer.eye"),
    "nested 3000 deep": ("path: " + "[" * 3000 + "]" * 3000 + "\n", "nested too deeply"),
    "alias inside itself": ("path: &a [*a]\n", "refers to itself"),
}


def assert_bad_input(result, *fragments):
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0]
    assert "Traceback" not in result.output


@pytest.mark.parametrize("case", BAD_SPECS)
@pytest.mark.parametrize("command", ["evaluate", "sweep-tpose", "trace"])
def test_bad_spec_exits_2_with_one_line_and_writes_nothing(tmp_path, case, command):
    text, fragment = BAD_SPECS[case]
    spec = tmp_path / "bad.yaml"
    spec.write_text(text)
    out = tmp_path / "out"
    result = runner.invoke(app, [command, str(spec), "--out", str(out)])
    assert_bad_input(result, str(spec), fragment)
    assert not out.exists()


def test_missing_file_and_directory(tmp_path):
    out = tmp_path / "out"
    assert_bad_input(runner.invoke(app, ["evaluate", str(tmp_path / "nope.yaml"), "--out", str(out)]), "no such file")
    assert_bad_input(runner.invoke(app, ["evaluate", str(tmp_path), "--out", str(out)]), "is a directory")
    assert not out.exists()


def test_set_on_a_key_that_does_not_exist(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text("seed: 1\n")
    out = tmp_path / "out"
    result = runner.invoke(app, ["evaluate", str(spec), "--set", "path.sped=0.3", "--out", str(out)])
    assert_bad_input(result, "path.sped", "unknown key", str(spec))
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["evaluate", "SPEC", "--trials", "0"], "--trials"),
        (["evaluate", "SPEC", "--trials", "many"], "--trials"),
        (["evaluate", "SPEC", "--backend", "mpi"], "--backend"),
        (["sweep-tpose", "SPEC", "--points", "1"], "--points"),
        (["render", "SPEC", "--size", "big"], "--size"),
        (["render", "SPEC", "--size", "0x0"], "--size 0x0: expected WxH in pixels, each 16 to 4096"),
        (["render", "SPEC", "--size", "4097x16"], "--size 4097x16"),
        (["render", "SPEC", "--size", "9" * 5000 + "x16"], "--size 9999"),
        (["frobnicate"], "No such command"),
    ],
)
def test_bad_options_exit_2(tmp_path, args, fragment):
    spec = tmp_path / "s.yaml"
    spec.write_text("seed: 1\n")
    args = [str(spec) if a == "SPEC" else a for a in args]
    assert_bad_input(runner.invoke(app, args), fragment)


@pytest.mark.parametrize("name", ["sweep-tpose", "evaluate", "validate", "plot", "trace", "render"])
def test_help_describes_every_option(name):
    result = runner.invoke(app, [name, "--help"])
    assert result.exit_code == 0
    command = get_command(app).commands[name]
    for param in command.params:
        if param.param_type_name == "option":
            assert param.help, f"{name} {param.opts} has no help text"
            assert param.opts[0] in result.output


def test_top_level_help_lists_every_command():
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0
    for name in ("sweep-tpose", "evaluate", "validate", "plot", "trace", "render"):
        assert name in result.output


def test_plot_on_an_empty_folder_fails_cleanly(tmp_path):
    assert_bad_input(runner.invoke(app, ["plot", str(tmp_path)]), str(tmp_path))
    assert_bad_input(runner.invoke(app, ["plot", str(tmp_path / "missing")]), "missing")


def test_bare_dgrasp_prints_help_and_exits_0():
    result = runner.invoke(app, [])
    assert result.exit_code == 0
    assert result.stdout.startswith("Usage: dgrasp") and "evaluate" in result.stdout
    assert result.stderr == ""


def test_version():
    from dgrasp import __version__

    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0 and result.stdout == f"dgrasp {__version__}\n"


@pytest.mark.parametrize("name", ["", *get_command(app).commands])
def test_help_has_no_raw_placeholders_and_shows_defaults(name):
    result = runner.invoke(app, [name, "--help"] if name else ["--help"])
    assert result.exit_code == 0
    for placeholder in ("<bool>", "{spec}", "{SPEC}", "<path>", "<int", "<float", "<str>", "<text>"):
        assert placeholder not in result.output
    command = get_command(app).commands.get(name)
    for param in command.params if command else ():
        if param.param_type_name == "option" and not param.is_flag and param.opts[0] not in ("--set", "--grid"):
            assert "[default:" in result.output.split(param.opts[0], 1)[1].split("\n  -", 1)[0], param.opts


def test_defaults_are_shown_in_full():
    from dgrasp.jobs import default_workers

    text = " ".join(runner.invoke(app, ["evaluate", "--help"]).output.split())
    assert "[default: evaluate.trials]" in text
    assert "[default: results/<name>/evaluate/]" in text
    assert f"[default: {default_workers()}, this machine's cores]" in text
    assert "[default: $DGRASP_CACHE, else ~/.cache/dgrasp]" in text


@pytest.mark.parametrize(
    "args",
    [
        ["evaluate", "SPEC", "--out", ""],
        ["sweep-tpose", "SPEC", "--out", " "],
        ["trace", "SPEC", "--out", ""],
        ["render", "SPEC", "--out", ""],
        ["plot", "results", "--out", ""],
    ],
)
def test_an_empty_out_is_refused_and_nothing_lands_in_the_current_folder(tmp_path, monkeypatch, args):
    spec = tmp_path / "s.yaml"
    spec.write_text("seed: 1\n")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    result = runner.invoke(app, [str(spec) if a == "SPEC" else a for a in args])
    assert_bad_input(result, "--out", "empty path")
    assert os.listdir(work) == []


def _big(path):
    path.write_text("seed: 1\n#" + "x" * 300_000 + "\n")


def _bomb(path):
    lines = ['a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 9)]
    path.write_text("\n".join(lines).replace("a8: &a8", "predictor:\n  degree: &a8") + "\n")


@pytest.mark.parametrize(("make", "fragment"), [(_big, "a spec file is at most"), (_bomb, "predictor.degree")])
@pytest.mark.parametrize("command", ["evaluate", "validate"])
def test_specs_of_unbounded_size_are_one_line(tmp_path, make, fragment, command):
    spec = tmp_path / "huge.yaml"
    make(spec)
    start = time.perf_counter()
    extra = ["--out", str(tmp_path / "out")] if command == "evaluate" else []
    result = runner.invoke(app, [command, str(spec), *extra])
    assert_bad_input(result, str(spec), fragment)
    assert time.perf_counter() - start < 10
    assert not (tmp_path / "out").exists()


def test_a_spec_that_is_not_a_regular_file(tmp_path):
    assert_bad_input(runner.invoke(app, ["validate", "/dev/zero"]), "/dev/zero", "not a regular file")


@pytest.mark.parametrize("how", ["env", "option"])
def test_a_cache_that_is_a_file_is_refused(tmp_path, monkeypatch, how):
    monkeypatch.setenv("DGRASP_CACHE", os.environ["DGRASP_CACHE"])  # --cache sets it for the process: restore it
    cache = tmp_path / "cache"
    cache.write_text("not a folder\n")
    args = ["evaluate", SMOKE, "--out", str(tmp_path / "out")]
    if how == "env":
        monkeypatch.setenv("DGRASP_CACHE", str(cache))
    else:
        args += ["--cache", str(cache)]
    assert_bad_input(runner.invoke(app, args), str(cache), "is a file, not a folder")
    assert not (tmp_path / "out").exists()


def test_an_unreachable_scheduler_is_one_line_and_quick(tmp_path):
    pytest.importorskip("distributed")
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    start = time.perf_counter()
    args = ["evaluate", SMOKE, "--out", str(tmp_path / "out"), "--backend", "dask", "--scheduler"]
    result = runner.invoke(app, [*args, f"tcp://127.0.0.1:{port}"])
    assert_bad_input(result, f"--scheduler tcp://127.0.0.1:{port}", "no Dask scheduler answers")
    assert time.perf_counter() - start < 10
    assert_bad_input(runner.invoke(app, ["evaluate", SMOKE, "--scheduler", "tcp://x:1"]), "only with --backend dask")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("grid", "fragment"),
    [
        (["path.speed=0.2,0.2"], "0.2 and 0.2 are the same value"),
        (["path.speed=0.2,2e-1"], "0.2 and 2e-1 are the same value"),
        (["evaluate.trials=1,2"], "cannot be a grid key"),
        (["path.speed=0.1", "path.speed=0.2"], "given twice"),
    ],
)
def test_grids_that_would_run_trials_twice_are_refused(tmp_path, grid, fragment):
    args = ["evaluate", SMOKE, "--out", str(tmp_path / "out")] + [a for g in grid for a in ("--grid", g)]
    assert_bad_input(runner.invoke(app, args), "--grid", fragment)
    assert not (tmp_path / "out").exists()


def test_unwritable_outputs_are_refused_before_anything_runs(tmp_path, monkeypatch):
    afile = tmp_path / "file"
    afile.write_text("x\n")
    assert_bad_input(runner.invoke(app, ["evaluate", SMOKE, "--out", str(afile / "sub")]), "is not a directory")
    out = tmp_path / "out"
    (out / "trials.csv").mkdir(parents=True)
    assert_bad_input(runner.invoke(app, ["evaluate", SMOKE, "--out", str(out)]), "trials.csv exists and is not a file")
    assert sorted(p.name for p in out.iterdir()) == ["trials.csv"]
    real_access = os.access

    def access(path, mode):  # root may write anywhere: pretend tmp_path is read-only
        return real_access(path, mode) and not (mode & os.W_OK and str(path).startswith(str(tmp_path)))

    monkeypatch.setattr(preflight.os, "access", access)
    assert_bad_input(runner.invoke(app, ["evaluate", SMOKE, "--out", str(tmp_path / "new")]), "is not writable")
    assert not (tmp_path / "new").exists()


def test_plot_of_several_folders_needs_an_out(tmp_path):
    assert_bad_input(runner.invoke(app, ["plot", str(tmp_path), str(tmp_path)]), "--out")


@pytest.mark.parametrize("command", ["evaluate", "sweep-tpose", "trace"])
def test_a_run_folder_held_by_another_run_is_refused(tmp_path, command):
    out = tmp_path / "run"
    with RunLock(out, "dgrasp evaluate other.yaml"):
        before = sorted(p.name for p in out.iterdir())
        spec = SMOKE if command != "sweep-tpose" else str(EXPERIMENTS / "tpose.yaml")
        result = runner.invoke(app, [command, spec, "--out", str(out)])
        assert_bad_input(result, f"{out}: in use by another dgrasp run (pid {os.getpid()}", "other.yaml")
        assert sorted(p.name for p in out.iterdir()) == before


def test_plot_without_out_writes_next_to_its_run_folder(tmp_path, monkeypatch):
    from dgrasp.report import plots

    run = shutil.copytree(ROOT / "results" / "tpose", tmp_path / "runs" / "tpose")
    drawn = []

    def plot_all(sources, out_dir):  # the routing is under test here; test_plots.py draws for real
        drawn.append(Path(out_dir))
        return [Path(out_dir) / "fig4_tpose.png"]

    monkeypatch.setattr(plots, "plot_all", plot_all)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    result = runner.invoke(app, ["plot", str(run)])
    assert result.exit_code == 0, result.output
    assert drawn == [run / "figures"] and os.listdir(work) == []


@pytest.mark.parametrize(("command", "other"), [("evaluate", "sweep-tpose"), ("trace", "evaluate")])
def test_another_commands_run_folder_is_not_overwritten(tmp_path, command, other):
    out = tmp_path / "run"
    out.mkdir()
    (out / "run.json").write_text(f'{{"command": "{other}", "status": "ok"}}\n')
    result = runner.invoke(app, [command, SMOKE, "--out", str(out)])
    assert_bad_input(result, str(out), f"holds a `{other}` run")
    assert sorted(p.name for p in out.iterdir()) == ["run.json"]
