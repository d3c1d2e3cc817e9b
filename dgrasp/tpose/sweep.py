"""The t_pose sweep: the arm's measured move time from the pre-grasp pose to a grasp at (x_pregrasp, y), across y.

Every point starts from the same saved pre-grasp state (restoreState), so no point leaks into the next. The
resulting table is what the interception planner subtracts from its timeline (paper Fig. 4–6, Algorithm 4).
`table_key` is everything that changes a table: a cached table (dgrasp.tpose.cache) is used only under its key.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from dgrasp.planning.plans import PREGRASP_YAW
from dgrasp.spec import ExperimentSpec, SpecError

TABLE_FORMAT = 2  # bump when the sweep's method changes, so cached tables are rebuilt
AUTO_RANGE = (0.7, -0.7)  # y range of auto-built tables (m); unreachable points are kept as NaN
AUTO_STEP = 0.01
WALL_CLOCK_COLUMNS = ("ik_time_wall",)  # tpose.csv's columns of wall time (s): they differ between identical sweeps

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
    """`points` y values from y_start (iteration 0) to y_end (m), checked against the table and against what every
    t_pose table must be (dgrasp.tpose.checks.line_points): at least 2 points, each one different, in one direction.
    Raises ValueError naming the option."""
    lo, hi = spec.scene.table_y
    for name, v in (("--y-start", y_start), ("--y-end", y_end)):
        if not (np.isfinite(v) and lo <= v <= hi):
            raise ValueError(f"{name} {v}: outside the table's y extent [{lo}, {hi}] (scene.table_y)")
    if points < 2:
        raise ValueError("--points must be at least 2")
    if y_start == y_end:
        raise ValueError(f"--y-start and --y-end are both {y_start:g}: a sweep needs two different ends")
    ys = np.linspace(y_start, y_end, points)
    steps = np.diff(ys)
    if not ((steps > 0).all() or (steps < 0).all()):
        raise ValueError(
            f"--points {points} from {y_start:g} to {y_end:g}: steps of {abs(y_end - y_start) / (points - 1):.3g} m "
            "repeat y values in floating point; use fewer points or a wider range"
        )
    return ys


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


def auto_ys(spec: ExperimentSpec | None) -> np.ndarray:
    """The y values of an auto-built table (m): AUTO_RANGE in AUTO_STEP steps, within the table (spec None: the
    whole AUTO_RANGE). Raises SpecError naming scene.table_y when that leaves fewer than 2 points."""
    lo, hi = spec.scene.table_y if spec is not None else (-np.inf, np.inf)
    y_start, y_end = min(AUTO_RANGE[0], hi), max(AUTO_RANGE[1], lo)
    ys = np.round(np.arange(y_start, y_end - AUTO_STEP / 2, -AUTO_STEP), 6)
    if len(ys) < 2:
        raise SpecError(
            f"spec {spec.name!r}" if spec is not None else "spec",
            "scene.table_y",
            f"[{lo:g}, {hi:g}] holds {len(ys)} of the auto t_pose table's y points (every {AUTO_STEP:g} m from "
            f"{AUTO_RANGE[0]:g} to {AUTO_RANGE[1]:g} m) and a table needs 2; name one with planner.tpose_table",
        )
    return ys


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
    from dgrasp.jobs import Job, run_jobs

    points = [Job(key=str(i), fn=_sweep_job, args=(spec, i, float(y))) for i, y in enumerate(ys)]
    results = run_jobs(points, workers=workers, progress=progress, label="sweep")
    failed = [r for r in results if not r.ok]
    if failed:  # dgrasp's failure, not the arm's (an unreachable point is a row): never a half table
        first = failed[0]
        raise RuntimeError(
            f"t_pose sweep: {len(failed)} of {len(results)} points failed (y = {float(ys[int(first.key)]):+.3f}: "
            f"{first.error})"
        )
    rows = [r.value for r in results]
    frame = pd.DataFrame(rows, columns=COLUMNS).sort_values("iteration", kind="stable").reset_index(drop=True)
    return frame


def _sweep_job(spec: ExperimentSpec, iteration: int, y: float) -> dict:
    from dgrasp.sim.move_timer import sweep_context

    return sweep_context(spec).measure(iteration, y)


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
