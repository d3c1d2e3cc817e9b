"""What a large batch costs its parent process: the convergence check once per setting the predictor tells apart,
the summary in one pass over the trials, and table rewrites that never take more than their share of the time."""

import time

import numpy as np
import pandas as pd

from dgrasp.predict import configure
from dgrasp.runs import batch, live_tables, tables
from dgrasp.spec import load_spec
from dgrasp.spec.grid import GridPoint, grid_points
from tests.conftest import EXPERIMENTS

NOISY = load_spec(EXPERIMENTS / "smoke.yaml", ["predictor.converge_std=0.0001", "observer.noise_std=0.01"])


def test_the_convergence_check_runs_once_per_setting_the_predictor_tells_apart(monkeypatch):
    speeds = ",".join(f"{0.05 + 0.2 * i / 300:.6f}" for i in range(300))
    points = grid_points(NOISY, [f"path.speed={speeds}", "observer.noise_std=0.01,0.02"])
    calls = []
    real = configure.convergence_warning
    monkeypatch.setattr(configure, "convergence_warning", lambda spec: calls.append(spec) or real(spec))
    start = time.perf_counter()
    warnings = batch.convergence_warnings(points)
    assert len(calls) == 2 and len(warnings) == 2 and time.perf_counter() - start < 2.0
    assert warnings == list(dict.fromkeys(real(p.spec) for p in points[::299]))  # the same lines as one by one


def test_the_convergence_key_sees_what_the_check_reads():
    circle = load_spec(EXPERIMENTS / "circular.yaml", ["predictor.omega=path"])
    faster = load_spec(EXPERIMENTS / "circular.yaml", ["predictor.omega=path", "path.speed=0.35"])
    assert configure.convergence_key(circle) != configure.convergence_key(faster)  # the path's ω changed
    slower_belt = load_spec(EXPERIMENTS / "smoke.yaml", ["path.speed=0.1"])
    assert configure.convergence_key(load_spec(EXPERIMENTS / "smoke.yaml")) == configure.convergence_key(slower_belt)


def synthetic_trials(settings, per_setting, seed=3):
    rng = np.random.default_rng(seed)
    n = settings * per_setting
    success = rng.random(n) < 0.8
    return pd.DataFrame(
        {
            "point": np.repeat(np.arange(settings), per_setting),
            "trial": np.tile(np.arange(per_setting), settings),
            "success": success,
            "failure_reason": np.where(
                success, "", rng.choice(["missed", "dropped", "collision", "lost_track", "slipped"], n)
            ),
            "grasp_time": np.where(success, rng.normal(2.5, 0.1, n), np.nan),
            "pred_error": np.where(rng.random(n) < 0.1, np.nan, rng.random(n) * 0.01),  # some never predicted
            "t_converged": rng.random(n),
            "sim_s": rng.random(n) * 5,
            "wall_s": rng.random(n),
        }
    ).sample(frac=1, random_state=1)  # the journal's completion order


def reference_summary(trials, points):
    """summary_frame as it was, setting by setting with a mask over every trial."""
    rows = []
    for i in range(len(points)):
        t = trials[trials["point"] == i]
        ok = t[t["success"].astype(bool)]
        failures = t.loc[~t["success"].astype(bool), "failure_reason"].value_counts()
        rows.append(
            (
                (len(t), len(ok), ok["grasp_time"].mean(), ok["grasp_time"].std(ddof=1) if len(ok) > 1 else np.nan),
                (t["pred_error"].mean(), t["t_converged"].mean(), t["sim_s"].sum(), t["wall_s"].sum()),
                "; ".join(f"{k}: {v}" for k, v in failures.items()),
            )
        )
    return rows


def test_the_summary_is_one_pass_and_the_same_numbers():
    points = [GridPoint(NOISY, {"seed": i}) for i in range(300)]  # the summary reads values and the spec
    trials = synthetic_trials(300, 4).query("not (point == 7 and trial > 0)")  # one setting with a single trial
    summary = tables.summary_frame(trials, points)
    counts = summary[["trials", "successes", "grasp_time_mean", "grasp_time_std"]].to_numpy(dtype=float)
    means = summary[["pred_error_mean", "t_converged_mean", "sim_s_total", "wall_s_total"]].to_numpy(dtype=float)
    want = reference_summary(trials, points)
    assert len(summary) == 300 and summary.loc[7, "trials"] == 1 and np.isnan(summary.loc[7, "grasp_time_std"])
    np.testing.assert_array_equal(counts, np.array([w[0] for w in want], dtype=float))  # bit for bit
    np.testing.assert_array_equal(means, np.array([w[1] for w in want], dtype=float))
    assert list(summary["failures"]) == [w[2] for w in want]


def test_table_rewrites_never_take_more_than_their_share(tmp_path, monkeypatch):
    clock = {"now": 0.0}
    monkeypatch.setattr(live_tables.time, "perf_counter", lambda: clock["now"])
    writes = []

    def slow_write(path, frame):  # every rewrite takes 0.5 s of the clock
        clock["now"] += 0.5 / 3
        writes.append(clock["now"])

    monkeypatch.setattr(live_tables, "atomic_write_csv", slow_write)
    monkeypatch.setattr(live_tables, "trials_frame", lambda records, points: pd.DataFrame())
    monkeypatch.setattr(live_tables, "summary_frame", lambda frame, points: pd.DataFrame())
    monkeypatch.setattr(live_tables, "examples_frame", lambda records, points: pd.DataFrame())
    t = live_tables.LiveTables([], tmp_path, [])
    for _ in range(2000):  # a record every 10 ms for 20 s
        clock["now"] += 0.01
        t.add({})
    rewrites = len(writes) // 3
    spent = rewrites * 0.5
    assert spent <= live_tables.REFRESH_SHARE * clock["now"] + 0.5  # the first rewrite is free to come at once
    assert rewrites >= 2  # and the tables still move


def stand_in(spec_json, trial, example=None):
    """A trial job that says whether it was asked for its geometry (module level: jobs are pickled)."""
    example = trial == batch.EXAMPLE_TRIAL if example is None else example
    row = {"trial": trial, "success": True, "failure_reason": ""}
    return {"row": row, "example": [[0.0, 0.0, 0.0, 0.0, True]] if example else None}


def test_only_the_first_settings_of_a_big_grid_record_their_geometry(monkeypatch):
    monkeypatch.setattr(batch, "_trial_job", stand_in)
    monkeypatch.setattr(batch.cache, "prepare_tables", lambda specs, workers=None: None)
    n = batch.EXAMPLE_SETTINGS + 3
    points = [GridPoint(NOISY, {"seed": i}) for i in range(n)]
    for i, p in enumerate(points):  # points of one spec share a config hash: give each its own (a cached property)
        p.__dict__["config_hash"] = f"{i:012d}"
    records = batch.run_batch(points, 2, workers=1)
    with_example = {(r["config"], r["trial"]) for r in records if r.get("example")}
    assert with_example == {(p.config_hash, 0) for p in points[: batch.EXAMPLE_SETTINGS]}
