"""Every t_pose table passes its checks before a planner reads it: a damaged cached table is reported in one line
and measured again, a damaged table file named by the spec is refused (exit 2 naming it). The damage is made here
from the committed tables of the tests' settings, on values none of them holds."""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from dgrasp.spec import SpecError, load_spec, with_overrides
from dgrasp.tpose import cache, checks, sweep
from dgrasp.tpose import plane as planes
from tests.conftest import EXPERIMENTS, ROOT, TABLES

SMOKE = EXPERIMENTS / "smoke.yaml"
AKINOLA = EXPERIMENTS / "akinola.yaml"


def reachable_row(frame, k=7):
    return frame.index[frame["reachable"]][k]


def set_time(frame, value):
    i = reachable_row(frame)
    frame.loc[i, "t_pose_actual"] = value
    frame.loc[i, "offset"] = value - frame.loc[i, "t_pose_estimate"]  # consistent, so the time itself is judged


def swap_y(frame):
    a, b = reachable_row(frame, 3), reachable_row(frame, 9)
    frame.loc[[a, b], "y"] = frame.loc[[b, a], "y"].to_numpy()


def repeat_y(frame):
    frame.loc[reachable_row(frame, 4), "y"] = frame.loc[reachable_row(frame, 5), "y"]


LINE_DAMAGE = {  # name -> (change to the frame in place, or a new frame; fragment of the reason)
    "NaN time where reachable": (lambda f: f.__setitem__("t_pose_actual", f["t_pose_actual"] * np.nan), "nan"),
    "infinite time": (lambda f: set_time(f, np.inf), "inf"),
    "negative time": (lambda f: set_time(f, -0.37), "-0.37"),
    "zero time": (lambda f: set_time(f, 0.0), "expected a time"),
    "absurd time": (lambda f: set_time(f, 7.3e4), "73000"),
    "time edited alone": (lambda f: f.__setitem__("t_pose_actual", f["t_pose_actual"] + 0.25), "offset"),
    "text for a time": (
        lambda f: f.__setitem__(
            "t_pose_actual", f["t_pose_actual"].astype(object).where(~f.index.isin([reachable_row(f)]), "fast")
        ),
        "expected a time",
    ),
    "y off the table": (lambda f: f.__setitem__("y", f["y"] * 1.9), "outside the table"),
    "infinite y": (lambda f: f.loc.__setitem__((0, "y"), np.inf), "finite"),
    "y out of order": (swap_y, "strictly"),
    "a repeated y": (repeat_y, "strictly"),
    "a column missing": (lambda f: f.drop(columns=["offset"]), "no column offset"),
    "a time where unreachable": (
        lambda f: f.loc.__setitem__((f.index[~f["reachable"]][0], "t_pose_actual"), 1.5),
        "unreachable",
    ),
    "rows lost from the end": (lambda f: f.drop(index=f.index[-9:]), None),
    "rows lost from the middle": (lambda f: f.drop(index=f.index[40:43]), "iteration"),
    "a negative IK time": (lambda f: f.loc.__setitem__((3, "ik_time_wall"), -1e-3), "ik_time_wall"),
    "one row": (lambda f: f.drop(index=f.index[1:]), "at least 2"),
}


def damaged(frame, case):
    changed = LINE_DAMAGE[case][0](frame)
    return frame if changed is None else changed


def smoke_table():
    spec = load_spec(SMOKE)
    return spec, pd.read_csv(TABLES / cache.line_path(spec).name)


def test_the_committed_tables_pass_their_checks():
    spec, frame = smoke_table()
    y, t = checks.line_points(frame, spec.scene.table_y, expected_y=sweep.auto_ys(spec))
    assert np.array_equal(y, frame["y"]) and np.isfinite(t).sum() == frame["reachable"].sum()
    posed = load_spec(AKINOLA)
    plane = planes.from_frame(pd.read_csv(TABLES / cache.plane_path(posed).name), posed)
    assert plane.reachable > 0.1


@pytest.mark.parametrize("case", LINE_DAMAGE)
def test_a_damaged_line_table_fails_its_check(case):
    spec, frame = smoke_table()
    frame, fragment = damaged(frame, case), LINE_DAMAGE[case][1]
    with pytest.raises(ValueError, match=None if fragment is None else fragment.replace("(", r"\(")):
        checks.line_points(frame, spec.scene.table_y, expected_y=sweep.auto_ys(spec))


def test_a_table_cut_short_passes_only_where_its_points_are_not_fixed():
    """A table named by file may cover less than the auto range; a cached one must hold every auto point."""
    spec, frame = smoke_table()
    short = frame.iloc[:-9]
    checks.line_points(short, spec.scene.table_y)
    with pytest.raises(ValueError, match="not the 141"):
        checks.line_points(short, spec.scene.table_y, expected_y=sweep.auto_ys(spec))


def test_a_slower_arm_allows_longer_moves():
    assert checks.max_t_pose({"velocity_scale": 0.1, "acceleration_scale": 1.0}) == pytest.approx(600.0)
    assert checks.max_t_pose({}) == checks.MAX_TPOSE_S


PLANE_DAMAGE = {
    "inf": (lambda t: t.__setitem__(np.flatnonzero(np.isfinite(t))[5], np.inf), "not a time"),
    "negative": (lambda t: t.__setitem__(np.flatnonzero(np.isfinite(t))[5], -2.0), "not a time"),
    "absurd": (lambda t: t.__setitem__(np.flatnonzero(np.isfinite(t))[5], 9.9e5), "not a time"),
    "off the reach": (lambda t: t.__setitem__(0, 1.0), "out of the robot's reach"),
    "all unreachable": (lambda t: t.__setitem__(slice(None), np.nan), "no point is reachable"),
}


@pytest.mark.parametrize("case", [*PLANE_DAMAGE, "a row lost", "a shifted grid", "text"])
def test_a_damaged_plane_fails_its_check(case):
    posed = load_spec(AKINOLA)
    frame = pd.read_csv(TABLES / cache.plane_path(posed).name)
    fragment = {"a row lost": "rows", "a shifted grid": "x values", "text": "text"}.get(case)
    if case in PLANE_DAMAGE:
        t = frame["t_pose"].to_numpy().copy()
        PLANE_DAMAGE[case][0](t)
        frame["t_pose"], fragment = t, PLANE_DAMAGE[case][1]
    elif case == "a row lost":
        frame = frame.drop(index=17)
    elif case == "a shifted grid":
        frame["x"] = frame["x"] + 0.013
    else:
        frame["t_pose"] = frame["t_pose"].astype(object)
        frame.loc[frame.index[frame["t_pose"].notna()][3], "t_pose"] = "slow"
    with pytest.raises(ValueError, match=fragment):
        planes.from_frame(frame, posed)


@pytest.fixture
def own_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("DGRASP_CACHE", str(tmp_path / "cache"))
    shutil.copytree(TABLES, tmp_path / "cache" / "tpose")
    return tmp_path / "cache" / "tpose"


@pytest.mark.parametrize("case", ["infinite time", "y out of order", "rows lost from the end"])
def test_a_damaged_cached_line_table_is_reported_and_built_again(own_cache, monkeypatch, capsys, case):
    spec, good = smoke_table()
    path = cache.line_path(spec)
    damaged(good.copy(), case).to_csv(path, index=False)
    assert cache.check_tables([spec]) == [path]  # counted as a table to build
    monkeypatch.setattr(sweep, "run_sweep", lambda *args, **kwargs: good)  # the rebuild, without 141 IK moves
    table = cache.line_table(spec)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{path}: a corrupt cached t_pose table" in err[0] and "building it again" in err[0]
    pd.testing.assert_frame_equal(pd.read_csv(path), good)
    assert np.array_equal(table.y, np.sort(good["y"]))
    assert cache.check_tables([spec]) == []


def test_a_damaged_cached_plane_is_reported_and_built_again(own_cache, monkeypatch, capsys):
    posed = load_spec(AKINOLA)
    path = cache.plane_path(posed)
    good = planes.from_frame(pd.read_csv(path), posed)
    frame = pd.read_csv(path)
    frame.loc[frame.index[frame["t_pose"].notna()][0], "t_pose"] = np.inf
    frame.to_csv(path, index=False)
    assert cache.check_tables([posed]) == [path]
    monkeypatch.setattr(planes, "build_plane", lambda *args, **kwargs: good)
    plane = cache.plane(posed)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{path}: a corrupt cached t_pose plane" in err[0]
    assert np.array_equal(plane.t, good.t, equal_nan=True)
    assert np.array_equal(planes.from_frame(pd.read_csv(path), posed).t, good.t, equal_nan=True)


def test_two_table_extents_never_share_a_cache_file():
    spec = load_spec(SMOKE)
    narrow = with_overrides(spec, ["scene.table_y=[-0.6, 0.6]"])
    wide = with_overrides(spec, ["scene.table_y=[-0.9, 0.9]"])
    assert cache.line_path(wide) == cache.line_path(spec) != cache.line_path(narrow)


def damaged_file(tmp_path, case):
    spec, frame = smoke_table()
    frame = damaged(frame, case)
    path = tmp_path / "tables" / "tpose.csv"
    path.parent.mkdir()
    frame.to_csv(path, index=False)
    (path.parent / "tpose.json").write_text(json.dumps(sweep.table_key(spec)))
    return path


@pytest.mark.parametrize("case", ["negative time", "a repeated y", "y off the table"])
def test_a_damaged_named_table_is_refused_in_one_line(tmp_path, case):
    path = damaged_file(tmp_path, case)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "tests" / "no_pybullet")}
    args = ["validate", str(SMOKE), "--set", f"planner.tpose_table={path}"]
    done = subprocess.run([sys.executable, "-m", "dgrasp", *args], capture_output=True, text=True, env=env, cwd=ROOT)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "planner.tpose_table" in lines[0], done.stderr
    assert "not a usable tpose.csv" in lines[0]


def test_a_damaged_named_table_is_refused_by_the_planner_too(tmp_path):
    spec = with_overrides(load_spec(SMOKE), [f"planner.tpose_table={damaged_file(tmp_path, 'absurd time')}"])
    with pytest.raises(SpecError, match="73000"):
        cache.line_table(spec)


@pytest.mark.sim
def test_a_run_rebuilds_a_damaged_cached_table_as_it_was(tmp_path):
    """A real `dgrasp evaluate` on a cache holding a damaged table of its setting: one note, the table measured
    again equal to the committed one (wall-clock column aside), the trial run on it."""
    spec = with_overrides(load_spec(SMOKE), ["scene.table_y=[-0.01, 0.56]"])  # 58 points to measure again
    cached = tmp_path / "cache" / "tpose"
    cached.mkdir(parents=True)
    env = {**os.environ, "DGRASP_CACHE": str(tmp_path / "cache")}
    os.environ["DGRASP_CACHE"], old = env["DGRASP_CACHE"], os.environ["DGRASP_CACHE"]
    try:
        path = cache.line_path(spec)
    finally:
        os.environ["DGRASP_CACHE"] = old
    _, full = smoke_table()
    good = full[full["y"].between(-0.01 - 1e-9, 0.56 + 1e-9)].reset_index(drop=True)
    good["iteration"] = range(len(good))
    broken = good.copy()
    set_time(broken, np.inf)
    broken.to_csv(path, index=False)
    path.with_suffix(".json").write_text(json.dumps(sweep.table_key(spec)))
    args = ["evaluate", str(SMOKE), "--set", "scene.table_y=[-0.01, 0.56]", "--trials", "1", "--workers", "1"]
    done = subprocess.run(
        [sys.executable, "-m", "dgrasp", *args, "--out", str(tmp_path / "run")],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    notes = [line for line in done.stderr.splitlines() if "corrupt" in line]
    assert notes == [
        f"dgrasp: {path}: a corrupt cached t_pose table (not a usable tpose.csv (t_pose_actual inf "
        "where reachable; expected a time in (0, 60] s)); building it again"
    ]
    rebuilt = pd.read_csv(path)
    wall = ["ik_time_wall"]
    pd.testing.assert_frame_equal(rebuilt.drop(columns=wall), good.drop(columns=wall), check_dtype=False)
    assert len(pd.read_csv(tmp_path / "run" / "trials.csv")) == 1


def double_every_time(frame):
    """Damage every check of a table's own passes: all times doubled, the offsets kept consistent."""
    for column in ("t_pose_actual", "t_pose_estimate", "offset"):
        frame[column] = frame[column] * 2


def test_a_table_edited_after_it_was_measured_is_known_by_its_digest(own_cache, monkeypatch, capsys):
    spec, good = smoke_table()
    path = cache.line_path(spec)
    cache.write_table(path, good, sweep.table_key(spec))  # as dgrasp writes it: with the digest of its bytes
    assert cache.check_tables([spec]) == []
    edited = good.copy()
    double_every_time(edited)
    checks.line_points(edited, spec.scene.table_y, expected_y=sweep.auto_ys(spec))  # the values alone look fine
    edited.to_csv(path, index=False)
    assert cache.check_tables([spec]) == [path]
    monkeypatch.setattr(sweep, "run_sweep", lambda *args, **kwargs: good)
    cache.line_table(spec)
    err = capsys.readouterr().err
    assert f"{path}: a corrupt cached t_pose table" in err and "changed since it was measured" in err
    assert cache.check_tables([spec]) == []


def test_a_named_table_edited_after_it_was_measured_is_refused(tmp_path):
    spec, good = smoke_table()
    path = tmp_path / "tpose.csv"
    cache.write_table(path, good, sweep.table_key(spec))
    double_every_time(good)
    good.to_csv(path, index=False)
    named = with_overrides(spec, [f"planner.tpose_table={path}"])
    with pytest.raises(SpecError, match=r"tpose.csv: planner.tpose_table: changed since it was measured"):
        cache.line_table(named)
