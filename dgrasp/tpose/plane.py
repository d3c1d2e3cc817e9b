"""The t_pose plane: the planner's move-time table over the whole table plane, for belts at any pose.

The paper's t_pose(y) table (dgrasp.tpose.sweep, `dgrasp sweep-tpose`) is measured along the pre-grasp line x =
x_pregrasp with the fingers across a y belt. A belt at another angle or place needs t_pose at every (x, y) it may
cross, and with the fingers across its direction: the grasp yaw alone changes the move time by up to ~0.9 s (the
wrist turns). So the plane is a grid over the table (`planner.tpose_step` apart, within PLANE_REACH of the robot
base) times PLANE_YAWS grasp yaws over half a turn, holding the planned move time of each point: the same IK-
verified, synchronised trapezoids the planner's candidates are judged by (their measured time matches the plan
within a few ms, which the t_pose sweep checks). It is built once per setting in worker processes and cached like
the auto table, keyed by what changes it. `lookup_check` measures the lookup against executed moves (as the paper's
Fig. 5 compares MoveIt's estimate with the actual time)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from dgrasp.jobs import Job, run_jobs
from dgrasp.spec import ExperimentSpec
from dgrasp.spec.path_section import ROBOT_BASE_XY
from dgrasp.tpose.checks import plane_grid
from dgrasp.tpose.lookup import TPosePlane
from dgrasp.tpose.sweep import table_key

PLANE_FORMAT = 1  # bump when the plane's method changes, so cached planes are rebuilt
PLANE_YAWS = 6  # grasp yaws over [0, π): 30° apart
# Grid points this far from the robot base (m): the Panda reached 0.28-0.78 m at the 0.25 m hover; the Fetch's arm
# is longer.
PLANE_REACH = {"panda": (0.2, 0.85), "fetch": (0.2, 1.15)}


def plane_key(spec: ExperimentSpec) -> dict:
    """Everything that changes a t_pose plane."""
    key = {k: v for k, v in table_key(spec).items() if k not in ("format", "yaw")}
    return {
        "plane_format": PLANE_FORMAT,
        **key,
        "table_x": list(spec.scene.table_x),
        "table_y": list(spec.scene.table_y),
        "step": spec.planner.tpose_step,
        "yaws": PLANE_YAWS,
        "reach": list(PLANE_REACH[spec.robot]),
    }


def grid(spec: ExperimentSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[tuple[int, int]]]:
    """The plane's x (nx,), y (ny,), yaws (nk,) and the (i, j) cells whose point is within PLANE_REACH of the base."""
    step = spec.planner.tpose_step
    xs = _axis(*spec.scene.table_x, step)
    ys = _axis(*spec.scene.table_y, step)
    yaws = np.arange(PLANE_YAWS) * math.pi / PLANE_YAWS
    bx, by = ROBOT_BASE_XY[spec.robot]
    near = [
        (i, j)
        for i, x in enumerate(xs)
        for j, y in enumerate(ys)
        if PLANE_REACH[spec.robot][0] <= math.hypot(x - bx, y - by) <= PLANE_REACH[spec.robot][1]
    ]
    return xs, ys, yaws, near


def _axis(lo: float, hi: float, step: float) -> np.ndarray:
    n = math.floor((hi - lo) / step + 1e-9)
    return np.round(lo + step * np.arange(n + 1), 9)


def build_plane(spec: ExperimentSpec, workers: int | None = 1, progress=None) -> TPosePlane:
    """Plan every grid point at every yaw (one job per (x, y)), in worker processes."""
    xs, ys, yaws, near = grid(spec)
    points = [
        Job(f"{i}:{j}", _plane_job, (spec.model_dump_json(), float(xs[i]), float(ys[j]), tuple(yaws))) for i, j in near
    ]
    t = np.full((len(xs), len(ys), len(yaws)), np.nan)
    results = run_jobs(points, workers=workers, progress=progress, label="plane")
    for (i, j), result in zip(near, results, strict=True):
        if not result.ok:
            raise RuntimeError(f"t_pose plane point failed: {result.error}\n{result.detail}")
        t[i, j] = result.value
    return TPosePlane(xs, ys, yaws, t, plane_key(spec))


def _plane_job(spec_json: str, x: float, y: float, yaws: tuple[float, ...]) -> list[float]:
    from dgrasp.sim.move_timer import sweep_context

    return sweep_context(ExperimentSpec.model_validate_json(spec_json)).plan_yaws(x, y, yaws)


def to_frame(plane: TPosePlane) -> pd.DataFrame:
    ix, iy, ik = np.meshgrid(range(len(plane.x)), range(len(plane.y)), range(len(plane.yaw)), indexing="ij")
    return pd.DataFrame(
        {"x": plane.x[ix.ravel()], "y": plane.y[iy.ravel()], "yaw": plane.yaw[ik.ravel()], "t_pose": plane.t.ravel()}
    )


def from_frame(frame: pd.DataFrame, spec: ExperimentSpec) -> TPosePlane:
    """The plane of `spec` from its to_frame() frame, checked against the grid of `spec` (ValueError)."""
    xs, ys, yaws, near = grid(spec)
    return plane_grid(frame, xs, ys, yaws, near, plane_key(spec))


def uses_plane(spec: ExperimentSpec) -> bool:
    """Whether the planner reads the plane: planner.tpose_grid plane, or auto for a belt turned or posed."""
    grid_kind = spec.planner.tpose_grid
    if grid_kind != "auto":
        return grid_kind == "plane"
    return getattr(spec.path, "turned", False)


# -- the lookup's error against executed moves ----------------------------------------------------------------


def lookup_check(spec: ExperimentSpec, plane: TPosePlane, samples: int, seed: int = 0, workers=1) -> pd.DataFrame:
    """Run `samples` grasp moves at random (x, y, yaw) where the plane says reachable, and compare the plane's
    lookup with the plan and with the measured time (one row per sample; offsets in s)."""
    rng = np.random.default_rng(seed)
    rows, tries = [], 0
    while len(rows) < samples and tries < 50 * samples:
        tries += 1
        x, y = rng.uniform(*spec.scene.table_x), rng.uniform(*spec.scene.table_y)
        yaw = rng.uniform(0, math.pi)
        looked = float(plane.at(np.array([[x, y]]), np.array([yaw]))[0])
        if np.isfinite(looked):
            rows.append((x, y, yaw, looked))
    points = [Job(str(i), _measure_job, (spec.model_dump_json(), i, *row[:3])) for i, row in enumerate(rows)]
    measured = [r.value for r in run_jobs(points, workers=workers, label="lookup")]
    frame = pd.DataFrame(rows, columns=["x", "y", "yaw", "t_pose_lookup"])
    frame["t_pose_estimate"] = [m["t_pose_estimate"] for m in measured]
    frame["t_pose_actual"] = [m["t_pose_actual"] for m in measured]
    frame["lookup_error"] = frame["t_pose_lookup"] - frame["t_pose_actual"]
    frame["offset"] = frame["t_pose_actual"] - frame["t_pose_estimate"]
    return frame


def _measure_job(spec_json: str, i: int, x: float, y: float, yaw: float) -> dict:
    from dgrasp.sim.move_timer import sweep_context

    return sweep_context(ExperimentSpec.model_validate_json(spec_json)).measure(i, y, x=x, yaw=yaw)


def lookup_summary(frame: pd.DataFrame) -> str:
    ok = frame[np.isfinite(frame["t_pose_actual"])]
    err = ok["lookup_error"].abs()
    return (
        f"t_pose plane lookup vs measured moves at {len(ok)} random (x, y, yaw): mean |error| "
        f"{err.mean() * 1000:.0f} ms, p95 {np.percentile(err, 95) * 1000:.0f} ms, max {err.max() * 1000:.0f} ms; "
        f"bias {ok['lookup_error'].mean() * 1000:+.0f} ms; execution offset max "
        f"{ok['offset'].abs().max() * 1000:.1f} ms ({len(frame) - len(ok)} unreachable in fact)"
    )
