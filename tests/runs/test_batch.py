"""`dgrasp evaluate`: files per the contract, determinism across runs and workers, grids, resume, crashes."""

import json

import pandas as pd
import pytest
from typer.testing import CliRunner

from dgrasp.cli.app import app
from dgrasp.runs import batch as evaluate
from dgrasp.spec import load_spec
from dgrasp.trial.run import WALL_CLOCK_COLUMNS
from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim
runner = CliRunner()
SMOKE = str(EXPERIMENTS / "smoke.yaml")

TRIAL_COLUMNS = [
    "trial",
    "seed",
    "path",
    "speed",
    "success",
    "failure_reason",
    "grasp_time",
    "t_intercept",
    "intercept_x",
    "intercept_y",
    "pred_error",
    "plan_wall_s",
]
SUMMARY_COLUMNS = [
    "path",
    "speed",
    "trials",
    "successes",
    "success_rate",
    "grasp_time_mean",
    "grasp_time_std",
    "pred_error_mean",
]


def run(args):
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    return result


def stable(frame):
    return frame.drop(columns=[c for c in WALL_CLOCK_COLUMNS if c in frame.columns])


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    result = run(["evaluate", SMOKE, "--out", str(out), "--workers", "1"])
    return out, result


def test_writes_the_contract_files(serial):
    out, result = serial
    trials = pd.read_csv(out / "trials.csv")
    summary = pd.read_csv(out / "summary.csv")
    assert list(trials["trial"]) == [0, 1, 2]
    assert set(TRIAL_COLUMNS) <= set(trials.columns)
    assert set(SUMMARY_COLUMNS) <= set(summary.columns)
    assert summary.loc[0, "trials"] == 3 and summary.loc[0, "successes"] == trials["success"].sum()
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "ok" and info["seed"] == 7
    from dgrasp.trial.recorder import TRIALS_SCHEMA, TrialResult

    assert info["trials_schema"] == TRIALS_SCHEMA
    trial_columns = [c for c in trials.columns if c in TrialResult.columns()]
    assert trial_columns == list(TrialResult.columns())  # in order
    assert load_spec(out / "spec.yaml") == load_spec(SMOKE)
    assert "success_rate" in result.output  # the summary table on stdout
    assert "pybullet build time" not in result.output
    assert len((out / "trials.jsonl").read_text().splitlines()) == 3


def test_workers_do_not_change_the_results(serial, tmp_path):
    out, _ = serial
    run(["evaluate", SMOKE, "--out", str(tmp_path), "--workers", "2"])
    a, b = pd.read_csv(out / "trials.csv"), pd.read_csv(tmp_path / "trials.csv")
    pd.testing.assert_frame_equal(stable(a), stable(b))


def test_trial_alone_equals_trial_in_a_batch(serial):
    from dgrasp.trial.run import run_trial

    out, _ = serial
    batch = pd.read_csv(out / "trials.csv")
    import io

    alone = pd.read_csv(io.StringIO(pd.DataFrame([run_trial(load_spec(SMOKE), 2).row()]).to_csv(index=False)))
    row = batch[batch["trial"] == 2].drop(columns=["point"]).reset_index(drop=True)
    cols = [c for c in alone.columns if c not in WALL_CLOCK_COLUMNS and c != "detail"]
    pd.testing.assert_frame_equal(row[cols], alone[cols], check_dtype=False)


def test_grid_gives_one_summary_row_per_point(tmp_path):
    run(
        [
            "evaluate",
            SMOKE,
            "--out",
            str(tmp_path),
            "--trials",
            "1",
            "--grid",
            "path.speed=0.1,0.2",
            "--grid",
            "predictor.lam=0.98,1.0",
        ]
    )
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert len(summary) == 4
    assert list(summary["path.speed"]) == [0.1, 0.1, 0.2, 0.2]
    assert list(summary["predictor.lam"]) == [0.98, 1.0, 0.98, 1.0]
    assert len(pd.read_csv(tmp_path / "trials.csv")) == 4


def test_resume_skips_finished_trials_and_tolerates_a_torn_line(serial, tmp_path):
    out, _ = serial
    lines = (out / "trials.jsonl").read_text().splitlines()
    (tmp_path / "trials.jsonl").write_text(lines[0] + "\n" + lines[1][: len(lines[1]) // 2])
    run(["evaluate", SMOKE, "--out", str(tmp_path), "--resume", "--workers", "1"])
    journal = [json.loads(x) for x in (tmp_path / "trials.jsonl").read_text().splitlines()]
    assert sorted(r["trial"] for r in journal) == [0, 1, 2]
    pd.testing.assert_frame_equal(stable(pd.read_csv(out / "trials.csv")), stable(pd.read_csv(tmp_path / "trials.csv")))


_REAL_TRIAL_JOB = evaluate._trial_job


def crash_on_trial_one(spec_json, trial):
    """A trial job whose worker process dies on trial 1 (module level, so the pool can pickle it)."""
    import os

    if trial == 1:
        os._exit(9)
    return _REAL_TRIAL_JOB(spec_json, trial)


def test_a_crashing_trial_is_recorded_and_the_batch_completes_saying_so(tmp_path, monkeypatch):
    monkeypatch.setattr(evaluate, "_trial_job", crash_on_trial_one)
    result = runner.invoke(app, ["evaluate", SMOKE, "--out", str(tmp_path), "--workers", "2"])
    assert result.exit_code == 3, result.output  # some trials errored: a status of its own, and one line on stderr
    assert result.stderr.strip().splitlines() == [
        "dgrasp evaluate: 1 of 3 trials errored, the rest are results (the first: crash: worker died (exit code 9)); "
        f"see {tmp_path}/trials.csv"
    ]
    info = json.loads((tmp_path / "run.json").read_text())
    assert info["status"] == "ok" and info["finished"] == 3 and info["errored"] == 1
    trials = pd.read_csv(tmp_path / "trials.csv")
    assert list(trials["trial"]) == [0, 1, 2]
    assert trials.loc[1, "failure_reason"] == "crash" and not trials.loc[1, "success"]
    assert trials.loc[0, "success"] and trials.loc[2, "success"]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--set", "path.type=spiral"], "path.type"),
        (["--set", "path.x=1.5"], "outside the table"),
        (["--set", "scene.table_x=[-0.3, 2.0]", "--set", "path.x=1.5"], "never comes within"),
        (["--grid", "path.speed=0.1,-1"], "path.speed"),
    ],
)
def test_bad_input_is_refused_before_any_trial(tmp_path, args, fragment):
    out = tmp_path / "out"
    result = runner.invoke(app, ["evaluate", SMOKE, "--out", str(out), *args])
    assert result.exit_code == 2, result.output
    assert fragment in result.stderr and "Traceback" not in result.output
    assert not out.exists()


def test_dask_backend_matches_the_local_pool(serial, tmp_path):
    pytest.importorskip("distributed")
    out, _ = serial
    run(["evaluate", SMOKE, "--out", str(tmp_path), "--backend", "dask", "--workers", "2"])
    pd.testing.assert_frame_equal(stable(pd.read_csv(out / "trials.csv")), stable(pd.read_csv(tmp_path / "trials.csv")))


def test_ctrl_c_keeps_finished_trials_and_resume_completes_the_run(tmp_path):
    """SIGINT mid-run: exit 130, finished trials kept, the resume command printed; --resume then gives exactly the
    trials of an uninterrupted run."""
    import os
    import signal
    import subprocess
    import sys
    import time

    trials = 12  # with 2 workers, a few more finish between the third and the signal; never all of them
    base = [sys.executable, "-m", "dgrasp", "evaluate", SMOKE, "--trials", str(trials), "--workers", "2"]
    env = {**os.environ, "DGRASP_PROGRESS": "0"}
    interrupted = tmp_path / "interrupted"
    proc = subprocess.Popen(
        [*base, "--out", str(interrupted)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    journal = interrupted / "trials.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and (not journal.exists() or len(journal.read_text().splitlines()) < 3):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, (out, err)
    assert "--resume" in err
    kept = len(journal.read_text().splitlines())
    assert 3 <= kept < trials
    assert len(pd.read_csv(interrupted / "trials.csv")) == kept
    assert json.loads((interrupted / "run.json").read_text())["status"] == "interrupted"
    resumed = subprocess.run([*base, "--out", str(interrupted), "--resume"], env=env, capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    whole = subprocess.run([*base, "--out", str(tmp_path / "whole")], env=env, capture_output=True, text=True)
    assert whole.returncode == 0, whole.stderr
    a, b = pd.read_csv(interrupted / "trials.csv"), pd.read_csv(tmp_path / "whole" / "trials.csv")
    assert sorted(a["trial"]) == list(range(trials))
    pd.testing.assert_frame_equal(stable(a), stable(b))
