"""Run folders nothing can corrupt, end to end: the lock between two real processes, SIGTERM, refusing to destroy
finished trials, hand-damaged journals on --resume, errors after the folder exists, tables and cache checked first,
and every trial erroring. Each case runs `dgrasp evaluate` for real on experiments/smoke.yaml (1–3 trials)."""

import json
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time

import pandas as pd
import pytest
from typer.testing import CliRunner

from dgrasp import files
from dgrasp.cli.app import app
from dgrasp.failures import Failure
from dgrasp.runs import batch as evaluate
from dgrasp.runs import live_tables
from dgrasp.spec import load_spec
from dgrasp.tpose import cache, sweep
from dgrasp.trial.run import WALL_CLOCK_COLUMNS
from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim
runner = CliRunner()
SMOKE = str(EXPERIMENTS / "smoke.yaml")
DGRASP = [sys.executable, "-m", "dgrasp"]


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def one_line(result, code=2):
    assert result.exit_code == code, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.output, result.stderr
    return lines[0]


def snapshot(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished run folder of smoke.yaml: 3 trials, their journal, the CSVs, spec.yaml and run.json."""
    out = tmp_path_factory.mktemp("finished") / "run"
    result = invoke("evaluate", SMOKE, "--out", out, "--workers", "1")
    assert result.exit_code == 0, result.output
    return out


@pytest.fixture
def copy(finished, tmp_path):
    return shutil.copytree(finished, tmp_path / "run")


def quiet_env():
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "DGRASP_PROGRESS")}
    return {**env, "TERM": "xterm"}


def test_a_second_run_is_refused_naming_the_holder_and_sigterm_interrupts_the_first(finished, tmp_path):
    """Two real processes into one --out: B is refused (exit 2, one line naming A's pid) while A runs; SIGTERM then
    stops A like Ctrl-C (exit 130, run.json interrupted, the lock released) with only A's trials in the folder."""
    out = tmp_path / "run"
    a = subprocess.Popen(
        [*DGRASP, "evaluate", SMOKE, "--trials", "12", "--workers", "1", "--out", str(out)],
        env=quiet_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    journal = out / "trials.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and (not journal.exists() or not journal.read_text().strip()):
        time.sleep(0.05)
    b = subprocess.run(
        [*DGRASP, "evaluate", SMOKE, "--trials", "1", "--set", "seed=8", "--out", str(out)],
        env=quiet_env(),
        capture_output=True,
        text=True,
    )
    a.send_signal(signal.SIGTERM)
    _, a_err = a.communicate(timeout=60)
    assert b.returncode == 2, b.stderr
    lines = b.stderr.strip().splitlines()
    assert len(lines) == 1 and "in use by another dgrasp run" in lines[0]
    assert f"pid {a.pid} on {socket.gethostname()}" in lines[0]
    assert a.returncode == 130, a_err
    assert "--resume" in a_err and "ETA" not in a_err  # no progress bar into a pipe
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "interrupted" and info["pid"] == a.pid
    assert not (out / "run.lock").exists()
    records = [json.loads(x) for x in journal.read_text().splitlines()]
    assert 1 <= len(records) < 12 and {r["config"] for r in records} == set(info["settings"])
    assert len(pd.read_csv(out / "trials.csv")) == len(records)


def test_a_stale_lock_of_a_dead_process_is_reported_and_taken_over(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    out = tmp_path / "run"
    out.mkdir()
    lock = {"pid": pid, "host": socket.gethostname(), "command": "dgrasp evaluate old", "since": "2026-01-01"}
    (out / "run.lock").write_text(json.dumps(lock))
    result = invoke("evaluate", SMOKE, "--trials", "1", "--workers", "1", "--out", out)
    assert result.exit_code == 0, result.output
    assert f"stale lock of pid {pid} on {socket.gethostname()}" in result.stderr and "taken over" in result.stderr
    assert not (out / "run.lock").exists()
    assert json.loads((out / "run.json").read_text())["status"] == "ok"


def test_a_plain_rerun_is_refused_and_force_starts_over(copy):
    before = snapshot(copy)
    line = one_line(invoke("evaluate", SMOKE, "--out", copy, "--workers", "1"))
    assert line == f"3 finished trials in {copy}; --resume to continue, --force to start over"
    assert snapshot(copy) == before
    result = invoke("evaluate", SMOKE, "--out", copy, "--workers", "1", "--trials", "1", "--force")
    assert result.exit_code == 0, result.output
    assert (copy / "trials.jsonl.bak").read_bytes() == before["trials.jsonl"]
    assert len((copy / "trials.jsonl").read_text().splitlines()) == 1
    assert len(pd.read_csv(copy / "trials.csv")) == 1
    assert load_spec(copy / "spec.yaml").evaluate.trials == 1  # spec.yaml records the trials actually run


def _lines(folder):
    return (folder / "trials.jsonl").read_text().splitlines()


def _cut_middle(folder):
    lines = _lines(folder)
    lines[1] = lines[1][: len(lines[1]) // 2]
    (folder / "trials.jsonl").write_text("\n".join(lines) + "\n")


def _string_success(folder):
    lines = _lines(folder)
    lines[2] = lines[2].replace('"success": true', '"success": "yes"').replace('"success": false', '"success": "no"')
    (folder / "trials.jsonl").write_text("\n".join(lines) + "\n")


def _duplicate(folder):
    (folder / "trials.jsonl").write_text("\n".join([*_lines(folder), _lines(folder)[0]]) + "\n")


def _index_out_of_range(folder):
    lines = _lines(folder)
    record = json.loads(lines[1])
    record["trial"] = record["row"]["trial"] = 7  # a whole record of a run with more trials, not an edit
    lines[1] = journal_line(record)
    (folder / "trials.jsonl").write_text("\n".join(lines) + "\n")


def journal_line(record):
    from dgrasp.runs.journal import dumps

    return dumps(record)


def _missing_row(folder):
    lines = _lines(folder)
    record = json.loads(lines[0])
    del record["row"]["failure_reason"]
    lines[0] = json.dumps(record)
    (folder / "trials.jsonl").write_text("\n".join(lines) + "\n")


DAMAGED = {
    "a line cut in the middle": (_cut_middle, [], "line 2: not valid JSON"),
    "success as a string": (_string_success, [], "line 3: row.success is str"),
    "a missing field": (_missing_row, [], "line 1: missing row.failure_reason"),
    "a duplicate": (_duplicate, [], "line 4: trial 0 of setting"),
    "an index outside 0..N-1": (_index_out_of_range, [], "line 2: trial 7 is outside 0..2"),
    "--trials smaller than on disk": (
        None,
        ["--trials", "2"],
        "line 3: trial 2 is outside 0..1 (--trials 2); the "
        "journal holds trials up to 2: resume with --trials 3 or more",
    ),
    "another spec": (None, ["--set", "seed=8"], "line 1: a trial of another spec"),
}


@pytest.mark.parametrize("case", DAMAGED)
def test_a_hand_damaged_journal_is_refused_on_resume_and_left_as_it_was(copy, case):
    damage, extra, fragment = DAMAGED[case]
    if damage is not None:
        damage(copy)
    before = snapshot(copy)
    line = one_line(invoke("evaluate", SMOKE, "--out", copy, "--workers", "1", "--resume", *extra))
    assert fragment in line and str(copy / "trials.jsonl") in line
    assert snapshot(copy) == before


def test_resume_with_force_drops_the_bad_lines_and_completes(finished, copy):
    _cut_middle(copy)
    damaged = (copy / "trials.jsonl").read_bytes()
    result = invoke("evaluate", SMOKE, "--out", copy, "--workers", "1", "--resume", "--force")
    assert result.exit_code == 0, result.output
    assert "dropped 1 bad lines" in result.stderr
    assert (copy / "trials.jsonl.bak").read_bytes() == damaged
    a, b = pd.read_csv(finished / "trials.csv"), pd.read_csv(copy / "trials.csv")
    pd.testing.assert_frame_equal(a.drop(columns=list(WALL_CLOCK_COLUMNS)), b.drop(columns=list(WALL_CLOCK_COLUMNS)))


def test_an_error_after_the_folder_exists_loses_nothing_and_ends_failed(copy, monkeypatch):
    journal = (copy / "trials.jsonl").read_bytes()

    def a_bug(path, frame):
        raise RuntimeError("a bug in the table writer")

    monkeypatch.setattr(live_tables, "atomic_write_csv", a_bug)
    line = one_line(invoke("evaluate", SMOKE, "--out", copy, "--workers", "1", "--resume", "--trials", "4"), code=1)
    assert "internal error: RuntimeError" in line and f"traceback in {copy}/run.json" in line
    assert (copy / "trials.jsonl").read_bytes() == journal
    info = json.loads((copy / "run.json").read_text())
    assert info["status"] == "failed" and "a bug in the table writer" in info["error"] and info["traceback"]
    assert not (copy / "run.lock").exists()


@pytest.mark.parametrize(
    ("table", "fragment"),
    [("missing.csv", "no such t_pose table file"), ("garbage.csv", "not a usable tpose.csv")],
)
def test_a_bad_tpose_table_is_refused_before_the_folder_is_touched(copy, tmp_path, table, fragment):
    (tmp_path / "garbage.csv").write_text("y,reachable\n0.1,maybe\n")
    before = snapshot(copy)
    args = ["--set", f"planner.tpose_table={tmp_path / table}", "--resume", "--trials", "4"]
    line = one_line(invoke("evaluate", SMOKE, "--out", copy, "--workers", "1", *args))
    assert "planner.tpose_table" in line and fragment in line
    assert snapshot(copy) == before
    line = one_line(invoke("evaluate", SMOKE, "--out", tmp_path / "new", *args[:2]))
    assert fragment in line and not (tmp_path / "new").exists()


def test_a_corrupt_cached_table_is_reported_and_built_again(finished, tmp_path, monkeypatch):
    monkeypatch.setenv("DGRASP_CACHE", os.environ["DGRASP_CACHE"])  # --cache sets it for the process: restore it
    good = cache.cached_path(load_spec(SMOKE))
    cache_root = tmp_path / "cache"
    corrupt = cache_root / "tpose" / good.name
    corrupt.parent.mkdir(parents=True)
    corrupt.write_text("y,reachable,t_pose_actual\n0.1,True,oops\n")
    shutil.copy(good.with_suffix(".json"), corrupt.with_suffix(".json"))
    frame = pd.read_csv(good)
    monkeypatch.setattr(sweep, "run_sweep", lambda *args, **kwargs: frame)  # the rebuild, without 141 IK moves
    result = invoke(
        "evaluate", SMOKE, "--trials", "1", "--workers", "1", "--out", tmp_path / "run", "--cache", cache_root
    )
    assert result.exit_code == 0, result.output
    assert f"{corrupt}: a corrupt cached t_pose table" in result.stderr and "building it again" in result.stderr
    pd.testing.assert_frame_equal(pd.read_csv(corrupt), frame)


def test_a_relative_tpose_table_resolves_against_the_spec_folder(finished, tmp_path, monkeypatch):
    good = cache.cached_path(load_spec(SMOKE))
    specs = tmp_path / "specs"
    (specs / "tables").mkdir(parents=True)
    shutil.copy(good, specs / "tables" / "tpose.csv")
    shutil.copy(good.with_suffix(".json"), specs / "tables" / "tpose.json")
    smoke = (EXPERIMENTS / "smoke.yaml").read_text()
    text = smoke.replace("  horizon: 6\n", "  horizon: 6\n  tpose_table: tables/tpose.csv\n")
    (specs / "s.yaml").write_text(text)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    result = invoke("validate", specs / "s.yaml")
    assert result.exit_code == 0, result.output
    assert f"tpose_table: {specs / 'tables' / 'tpose.csv'}" in result.stdout


def always_raise(spec_json, trial):
    raise ValueError(f"a bug in trial {trial}")


def test_a_batch_in_which_every_trial_errored_exits_1_and_ends_failed(tmp_path, monkeypatch):
    monkeypatch.setattr(evaluate, "_trial_job", always_raise)
    out = tmp_path / "run"
    line = one_line(invoke("evaluate", SMOKE, "--trials", "2", "--workers", "1", "--out", out), code=1)
    assert "all 2 trials errored" in line and "a bug in trial" in line
    trials = pd.read_csv(out / "trials.csv")
    assert list(trials["failure_reason"]) == [Failure.ERROR.value] * 2 and not trials["success"].any()
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "failed" and "every trial errored" in info["error"]


def hang_on_trial_one(spec_json, trial):
    """A trial job that never returns for trial 1 and returns a stand-in row at once for the others (module
    level, so the pool can pickle it)."""
    if trial == 1:
        time.sleep(60)
    return {"row": {"trial": trial, "success": True, "failure_reason": ""}, "example": None}


def test_a_worker_past_its_wall_clock_limit_is_a_wall_timeout_not_a_sim_timeout(finished, monkeypatch):
    monkeypatch.setattr(evaluate, "_trial_job", hang_on_trial_one)
    points = evaluate.grid_points(load_spec(SMOKE), [])
    records = evaluate.run_batch(points, 2, workers=2, timeout=1.5)
    reasons = {r["trial"]: r["row"]["failure_reason"] for r in records}
    assert reasons == {0: "", 1: Failure.WALL_TIMEOUT.value} and Failure.WALL_TIMEOUT.value != Failure.TIMEOUT.value


def test_a_grid_of_list_values_runs_one_row_per_point(tmp_path):
    out = tmp_path / "run"
    result = invoke(
        "evaluate", SMOKE, "--trials", "1", "--workers", "1", "--out", out, "--grid", "predictor.degree=[0,1];[1,1]"
    )
    assert result.exit_code == 0, result.output
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary["predictor.degree"]) == ["[0, 1]", "[1, 1]"] and list(summary["trials"]) == [1, 1]
    assert len(pd.read_csv(out / "trials.csv")) == 2


def test_dry_run_prints_the_plan_and_writes_nothing(tmp_path):
    out = tmp_path / "run"
    grid = ["--grid", "path.speed=0.1,0.2", "--grid", "path.type=linear,sinusoidal"]
    result = invoke("evaluate", SMOKE, *grid, "--dry-run", "--out", out)
    assert result.exit_code == 0, result.output
    text = result.stdout
    assert "4 settings × 3 trials = 12 trials" in text
    assert "path.speed=0.1 path.type=linear" in text and "path.speed=0.2 path.type=sinusoidal" in text
    assert f"output folder: {out}" in text and "estimated wall time: ~" in text and "nothing was written" in text
    assert not out.exists()


def test_validate_prints_the_resolved_spec_and_its_derived_values():
    import yaml

    from dgrasp.spec import validate_spec

    result = invoke("validate", SMOKE, "--set", "path.speed=0.3")
    assert result.exit_code == 0, result.output
    assert validate_spec(yaml.safe_load(result.stdout), "out") == load_spec(SMOKE, ["path.speed=0.3"])
    assert "t_gripper: 0.300 s" in result.stdout
    assert "path extent on the table: x +0.600 … +0.600 m" in result.stdout
    assert "run-up: 0.037 m in 0.25 s" in result.stdout
    assert "path.speed" in one_line(invoke("validate", SMOKE, "--set", "path.speed=-1"))


def test_a_camera_looking_at_its_own_eye_is_refused():
    args = ["--set", "observer.type=camera", "--set", "observer.eye=[0.6, 0.0, 0.04]"]  # the side preset's target
    assert "observer.eye: equals observer.target" in one_line(invoke("validate", SMOKE, *args))


def test_files_are_group_and_other_readable(finished):
    mode = files.file_mode()
    table = cache.cached_path(load_spec(SMOKE))
    for path in [*finished.iterdir(), table, table.with_suffix(".json")]:
        assert oct(path.stat().st_mode & 0o777) == oct(mode), path


def test_a_progress_bar_on_a_terminal_shows_successes_and_eta(tmp_path):
    import pty

    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [*DGRASP, "evaluate", SMOKE, "--trials", "2", "--workers", "1", "--out", str(tmp_path / "run")],
        env={**quiet_env(), "COLUMNS": "160"},
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=slave,
    )
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    proc.wait(timeout=120)
    os.close(master)
    screen = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", b"".join(chunks).decode("utf-8", "replace"))
    assert proc.returncode == 0, screen
    assert re.search(r"trials .* 2/2 [0-2] succeeded \d+:\d\d:\d\d ETA", screen), screen


def storage_run(out, trials, limit=None):
    """`dgrasp evaluate` in a real process; with `limit`, no file it writes may grow past `limit` bytes
    (RLIMIT_FSIZE: the write fails with EFBIG, as on a full disk or quota)."""

    def cap():
        import resource

        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    args = [*DGRASP, "evaluate", SMOKE, "--trials", str(trials), "--workers", "1", "--out", str(out)]
    return subprocess.run(args, capture_output=True, text=True, env=quiet_env(), preexec_fn=cap if limit else None)


def assert_ended_failed_and_resumes(out, done, trials):
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 1 and len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    journal = (out / "trials.jsonl").read_bytes()
    kept = journal.count(b"\n")
    assert journal.endswith(b"\n") or not journal  # whole lines only: the failed write was cut back
    assert kept < trials
    assert f"the {kept} finished trials are kept" in lines[0] and lines[0].endswith(" --resume")
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "failed" and info["finished"] == kept and info["error"].startswith("storage: ")
    command = shlex.split(lines[0].split("resume with: ")[1])
    resumed = subprocess.run(command, capture_output=True, text=True, env=quiet_env())  # as printed
    assert resumed.returncode == 0, resumed.stderr
    records = [json.loads(x) for x in (out / "trials.jsonl").read_text().splitlines()]
    assert sorted(r["trial"] for r in records) == list(range(trials))  # exactly the missing trials ran
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "ok" and info["resumed"] == kept and info["finished"] == trials
    assert len(pd.read_csv(out / "trials.csv")) == trials


@pytest.mark.parametrize("limit", [40_000, 20_000])  # after some trials; at the very first (its record is ~28 kB)
def test_a_file_that_cannot_grow_ends_the_run_failed_and_resume_completes_it(tmp_path, limit):
    out = tmp_path / "run"
    trials = 12 if limit > 30_000 else 3  # a ~28 kB trial-0 record and ~1.5 kB after: the limit falls within
    assert_ended_failed_and_resumes(out, storage_run(out, trials, limit=limit), trials)


def test_ctrl_c_pressed_again_and_again_with_two_workers_keeps_the_resume_hint_and_the_counts(tmp_path):
    """Ctrl-C in a terminal reaches the whole process group, again and again: the first stops the run, the later
    ones wait for its ending (exit 130, the resume command, run.json interrupted with its counts)."""
    out = tmp_path / "run"
    args = [*DGRASP, "evaluate", SMOKE, "--trials", "60", "--workers", "2", "--out", str(out)]
    run = subprocess.Popen(args, env=quiet_env(), stderr=subprocess.PIPE, text=True, start_new_session=True)
    journal = out / "trials.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and (not journal.exists() or journal.read_bytes().count(b"\n") < 2):
        time.sleep(0.02)
    for i in range(12):  # pressed again and again while the run winds down, and a TERM among them
        os.killpg(run.pid, signal.SIGTERM if i == 3 else signal.SIGINT)
        time.sleep(0.01)
    _, err = run.communicate(timeout=60)
    assert run.returncode == 130, err
    lines = err.strip().splitlines()
    hint = [x for x in lines if x.startswith("dgrasp: interrupted;") and x.endswith(" --resume")]
    assert "Traceback" not in err and len(hint) == 1 and len(lines) <= 2, err  # and the later presses' note, once
    kept = journal.read_bytes().count(b"\n")
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "interrupted" and info["finished"] == kept < 60 and info["errored"] == 0
    assert len(pd.read_csv(out / "trials.csv")) == kept and not (out / "run.lock").exists()


def test_a_run_started_with_sigint_ignored_keeps_ignoring_it(tmp_path):
    """`dgrasp evaluate ... &` in a script starts with SIGINT ignored: a Ctrl-C meant for the foreground job must
    not stop it."""
    out = tmp_path / "run"
    args = [*DGRASP, "evaluate", SMOKE, "--trials", "6", "--workers", "1", "--out", str(out)]
    script = "trap '' INT; exec " + " ".join(shlex.quote(a) for a in args)  # as a shell starts `cmd &`
    run = subprocess.Popen(["sh", "-c", script], env=quiet_env(), stderr=subprocess.PIPE, text=True)
    journal = out / "trials.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and (not journal.exists() or not journal.read_bytes().count(b"\n")):
        time.sleep(0.02)
    run.send_signal(signal.SIGINT)
    _, err = run.communicate(timeout=120)
    assert run.returncode == 0, err
    assert json.loads((out / "run.json").read_text())["finished"] == 6


def test_a_run_folder_moved_under_a_live_run_is_followed_never_written_at_its_old_path(tmp_path):
    """`mv L L.old` while a run writes L, then a second run into a new L: the first ends failed in L.old (its
    journal, tables and run.json there, its run.lock gone, the command that resumes it there), the second's folder
    holds only the second's trials."""
    first, moved, trials = tmp_path / "L", tmp_path / "L.old", 16

    def evaluate(n, out):
        return [*DGRASP, "evaluate", SMOKE, "--trials", str(n), "--workers", "1", "--out", str(out)]

    run = subprocess.Popen(evaluate(trials, first), env=quiet_env(), stderr=subprocess.PIPE, text=True)
    journal, deadline = first / "trials.jsonl", time.time() + 120
    while time.time() < deadline and (not journal.exists() or journal.read_bytes().count(b"\n") < 2):
        time.sleep(0.02)
    first.rename(moved)
    second = subprocess.run(evaluate(2, first), env=quiet_env(), capture_output=True, text=True)
    _, err = run.communicate(timeout=120)
    assert second.returncode == 0, second.stderr
    assert (
        len(pd.read_csv(first / "trials.csv")) == 2 and json.loads((first / "run.json").read_text())["pid"] != run.pid
    )
    lines = err.strip().splitlines()
    assert run.returncode == 1 and len(lines) == 1 and f"moved to {moved}" in lines[0], err
    kept = (moved / "trials.jsonl").read_bytes().count(b"\n")
    info = json.loads((moved / "run.json").read_text())
    assert info["status"] == "failed" and info["error"].startswith("moved: ") and info["finished"] == kept
    assert len(pd.read_csv(moved / "trials.csv")) == kept and not (moved / "run.lock").exists()
    resumed = subprocess.run(shlex.split(lines[0].split("resume with: ")[1]), capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert sorted(json.loads(x)["trial"] for x in (moved / "trials.jsonl").read_text().splitlines()) == list(
        range(trials)
    )
