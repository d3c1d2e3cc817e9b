"""The t_pose sweep: the arm's measured move time from the pre-grasp pose to a grasp at (x_pregrasp, y), across y.

Every point starts from the same saved pre-grasp state (restoreState), so no point leaks into the next. The
resulting table is what the interception planner subtracts from its timeline (paper Fig. 4–6, Algorithm 4).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from dgrasp.errors import note
from dgrasp.files import atomic_write_csv, atomic_write_json, atomic_write_text
from dgrasp.planning.plans import PREGRASP_YAW
from dgrasp.planning.trapezoid import TPoseTable
from dgrasp.runs.folders import RunFolder
from dgrasp.spec import ExperimentSpec, SpecError, load_spec, spec_to_yaml

TABLE_FORMAT = 2  # bump when the sweep's method changes, so cached tables are rebuilt
AUTO_RANGE = (0.7, -0.7)  # y range of auto-built tables (m); unreachable points are kept as NaN
AUTO_STEP = 0.01

COLUMNS = [
    "iteration",
    "y",
    "t_pose_estimate",
    "t_pose_actual",
    "offset",
    "ik_time_wall",
    "ik_time_sim",
    "ik_calls",
    "reachable",
    "reason",
    "t_transfer",
    "t_descent",
    "joint_distance",
    "final_error_mm",
]


def y_values(points: int, y_start: float, y_end: float, spec: ExperimentSpec) -> np.ndarray:
    """`points` y values from y_start (iteration 0) to y_end, checked against the table (m)."""
    lo, hi = spec.scene.table_y
    for name, v in (("--y-start", y_start), ("--y-end", y_end)):
        if not (np.isfinite(v) and lo <= v <= hi):
            raise ValueError(f"{name} {v}: outside the table's y extent [{lo}, {hi}] (scene.table_y)")
    if points < 2:
        raise ValueError("--points must be at least 2")
    return np.linspace(y_start, y_end, points)


def table_key(spec: ExperimentSpec) -> dict:
    """Everything that changes a t_pose table. Tables with another key are never used silently."""
    return {
        "format": TABLE_FORMAT,
        "robot": spec.robot,
        "torso_height": spec.arm.torso_height if spec.robot == "fetch" else 0.0,
        "rate_hz": spec.sim.rate_hz,
        "pregrasp": list(spec.arm.pregrasp),
        "hover": spec.arm.hover,
        "grasp_z": spec.scene.belt_height + spec.object.size / 2,
        "velocity_scale": spec.arm.velocity_scale,
        "acceleration_scale": spec.arm.acceleration_scale,
        "ik_tol": spec.arm.ik_tol,
        "ik_solver": spec.planner.ik_solver,
        "yaw": round(float(sweep_yaw(spec)), 9),
    }


def sweep_yaw(spec: ExperimentSpec) -> float:
    """Grasp yaw of the sweep (rad): fingers closing across a belt along y."""
    return PREGRASP_YAW


def run_sweep(
    spec: ExperimentSpec,
    ys: np.ndarray,
    workers: int | None = 1,
    progress: Callable[[int, int], None] | None = None,
) -> pd.DataFrame:
    """Measure t_pose at each y; one row per point (see COLUMNS)."""
    from dgrasp import jobs as runner

    jobs = [runner.Job(key=str(i), fn=_sweep_job, args=(spec, i, float(y))) for i, y in enumerate(ys)]
    rows = [r.value for r in runner.run_jobs(jobs, workers=workers, progress=progress, label="sweep")]
    frame = pd.DataFrame(rows, columns=COLUMNS).sort_values("iteration", kind="stable").reset_index(drop=True)
    return frame


def _sweep_job(spec: ExperimentSpec, iteration: int, y: float) -> dict:
    from dgrasp.sim.move_timer import sweep_context

    return sweep_context(spec).measure(iteration, y)


def run_to_folder(spec: ExperimentSpec, ys: np.ndarray, out_dir: Path, workers: int | None = None) -> pd.DataFrame:
    """The `sweep-tpose` command: run the sweep and write tpose.csv, tpose.json, spec.yaml and run.json."""
    from dgrasp.jobs import rich_progress

    run = RunFolder(out_dir, "sweep-tpose", spec).start()
    try:
        with rich_progress("t_pose sweep", len(ys)) as progress:
            frame = run_sweep(spec, ys, workers=workers, progress=progress)
        atomic_write_csv(run.path / "tpose.csv", frame)
        atomic_write_json(run.path / "tpose.json", table_key(spec))
    except BaseException as exc:
        run.finish("interrupted" if isinstance(exc, KeyboardInterrupt) else "failed", error=repr(exc))
        raise
    run.finish("ok", points=len(frame))
    return frame


def summary_text(frame: pd.DataFrame) -> str:
    """The sweep's summary for stdout: t_pose, offset and IK statistics."""
    ok = frame[frame["reachable"]]
    lines = [f"t_pose sweep: {len(frame)} points, {len(ok)} reachable"]
    if len(ok):
        t, off = ok["t_pose_actual"], ok["offset"]
        i_min, i_max = t.idxmin(), t.idxmax()
        lines += [
            f"  t_pose actual   mean {t.mean():.3f} s  min {t.min():.3f} s (y = {ok.loc[i_min, 'y']:+.3f})  "
            f"max {t.max():.3f} s (y = {ok.loc[i_max, 'y']:+.3f})",
            f"  offset (actual - estimate)  mean {off.mean() * 1000:+.1f} ms  |offset| p95 "
            f"{np.percentile(off.abs(), 95) * 1000:.1f} ms  max {off.abs().max() * 1000:.1f} ms",
            f"  IK per point    median {ok['ik_time_wall'].median() * 1000:.2f} ms wall over "
            f"{ok['ik_calls'].median():.0f} solves ({ok['ik_time_wall'].sum() / ok['ik_calls'].sum() * 1000:.3f} ms "
            f"per solve); modelled {ok['ik_time_sim'].median() * 1000:.1f} ms",
        ]
    bad = frame[~frame["reachable"]]
    for _, row in bad.iterrows():
        lines.append(f"  unreachable at y = {row['y']:+.3f}: {row['reason']}")
    return "\n".join(lines)


# -- tables for the planner ---------------------------------------------------------------------------------


def cache_dir() -> Path:
    """Where auto-built t_pose tables are kept: $DGRASP_CACHE (what --cache sets), else ~/.cache/dgrasp."""
    root = os.environ.get("DGRASP_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "dgrasp"


def _key_hash(key: dict) -> str:
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]


def cached_path(spec: ExperimentSpec) -> Path:
    """The cache file of the auto-built t_pose table for `spec` (it may not exist yet)."""
    return cache_dir() / "tpose" / f"tpose-{_key_hash(table_key(spec))}.csv"


def load_table(path: Path, expected_key: dict | None = None) -> TPoseTable:
    """Read a tpose.csv; if expected_key is given, the table's key (tpose.json beside it, or the spec.yaml of its
    run folder) must match it. Raises SpecError naming planner.tpose_table."""
    path = Path(path)
    if path.is_dir():
        raise SpecError(str(path), "planner.tpose_table", "is a folder; expected a tpose.csv file")
    if not path.is_file():
        raise SpecError(str(path), "planner.tpose_table", "no such t_pose table file")
    table = _read_table(path)
    if expected_key is not None:
        key = _read_key(path)
        if key is None:
            raise SpecError(
                str(path), "planner.tpose_table", "no tpose.json or spec.yaml beside it to check it against"
            )
        diff = {k: (key.get(k), v) for k, v in expected_key.items() if key.get(k) != v}
        if diff:
            shown = ", ".join(f"{k}: table {a} vs spec {b}" for k, (a, b) in diff.items())
            raise SpecError(str(path), "planner.tpose_table", f"built for another setting ({shown})")
    return TPoseTable(table.y, table.t_pose, expected_key or {})


def _read_table(path: Path) -> TPoseTable:
    """The (y, t_pose) points of a tpose.csv, checked: numbers, distinct finite y, t_pose ≥ 0 where reachable."""

    def bad(why: str) -> SpecError:
        return SpecError(str(path), "planner.tpose_table", f"not a usable tpose.csv ({why})")

    try:
        frame = pd.read_csv(path)
    except (ValueError, OSError, UnicodeDecodeError, pd.errors.ParserError) as exc:
        raise bad(type(exc).__name__) from None
    missing = [c for c in ("y", "reachable", "t_pose_actual") if c not in frame.columns]
    if missing:
        raise bad(f"no column {', '.join(missing)}")
    reachable = frame["reachable"]
    if reachable.dtype != bool and not (pd.api.types.is_integer_dtype(reachable) and reachable.isin([0, 1]).all()):
        raise bad("reachable is not True/False")
    y = pd.to_numeric(frame["y"], errors="coerce").to_numpy(dtype=float)
    t = pd.to_numeric(frame["t_pose_actual"], errors="coerce").to_numpy(dtype=float)
    t = np.where(reachable.to_numpy(dtype=bool), t, np.nan)
    if len(y) < 2 or not np.isfinite(y).all() or len(np.unique(y)) != len(y):
        raise bad("y must be at least 2 distinct numbers")
    if np.any(t < 0) or not np.isfinite(t).any() or np.isinf(t).any():
        raise bad("t_pose_actual must be ≥ 0 s where reachable, and some point reachable")
    return TPoseTable.from_points(y, t)


def _read_key(path: Path) -> dict | None:
    sidecar = path.with_suffix(".json")
    if sidecar.is_file():
        try:
            key = json.loads(sidecar.read_text())
        except (ValueError, OSError, UnicodeDecodeError):
            raise SpecError(str(sidecar), "planner.tpose_table", "not a valid tpose.json") from None
        if not isinstance(key, dict):
            raise SpecError(str(sidecar), "planner.tpose_table", "not a valid tpose.json")
        return key
    spec_file = path.parent / "spec.yaml"
    if spec_file.is_file():
        return table_key(load_spec(spec_file))
    return None


def tpose_table(spec: ExperimentSpec, workers: int | None = 1, progress=None) -> TPoseTable:
    """The planner's t_pose table: the file named by planner.tpose_table (checked), or a cached auto-built one
    (a corrupt cache file is reported and built again)."""
    key = table_key(spec)
    if spec.planner.tpose_table != "auto":
        return load_table(Path(spec.planner.tpose_table), key)
    path = cached_path(spec)
    if path.is_file():
        try:
            return load_table(path, key)
        except SpecError as exc:
            note(f"{path}: a corrupt cached t_pose table ({exc.message}); building it again")
    lo, hi = spec.scene.table_y
    y_start, y_end = min(AUTO_RANGE[0], hi), max(AUTO_RANGE[1], lo)
    ys = np.round(np.arange(y_start, y_end - AUTO_STEP / 2, -AUTO_STEP), 6)
    frame = run_sweep(spec, ys, workers=workers, progress=progress)
    atomic_write_csv(path, frame)
    atomic_write_json(path.with_suffix(".json"), key)
    atomic_write_text(path.parent / f"tpose-{_key_hash(key)}.spec.yaml", spec_to_yaml(spec))
    return load_table(path, key)
