"""The command line: exit codes, one-line errors, nothing written on bad input."""

import pytest
from typer.main import get_command
from typer.testing import CliRunner

from dgrasp.cli import app

runner = CliRunner()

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
}


def run(args, cwd):
    with runner.isolated_filesystem(temp_dir=cwd):
        result = runner.invoke(app, args)
    return result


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
        (["frobnicate"], "No such command"),
    ],
)
def test_bad_options_exit_2(tmp_path, args, fragment):
    spec = tmp_path / "s.yaml"
    spec.write_text("seed: 1\n")
    args = [str(spec) if a == "SPEC" else a for a in args]
    assert_bad_input(runner.invoke(app, args), fragment)


@pytest.mark.parametrize("name", ["sweep-tpose", "evaluate", "plot", "trace", "render"])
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
    for name in ("sweep-tpose", "evaluate", "plot", "trace", "render"):
        assert name in result.output


def test_plot_on_an_empty_folder_fails_cleanly(tmp_path):
    assert_bad_input(runner.invoke(app, ["plot", str(tmp_path)]), str(tmp_path))
    assert_bad_input(runner.invoke(app, ["plot", str(tmp_path / "missing")]), "missing")
