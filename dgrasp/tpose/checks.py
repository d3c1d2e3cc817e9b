"""What makes a t_pose table usable (pure): the checks every table passes before a planner reads it, whether
dgrasp measured it (sweep-tpose, the cache) or a user names it. A table that fails is never used: a cached one is
measured again, a named one is refused. Each check raises ValueError saying what is wrong.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from dgrasp.tpose.lookup import TPosePlane

MAX_TPOSE_S = 60.0  # longest believable move at full speed (s); the paper's longest t_pose is 5.3 s
LINE_COLUMNS = ("iteration", "y", "t_pose_estimate", "t_pose_actual", "offset", "ik_time_wall", "ik_time_sim")
PLANE_COLUMNS = ("x", "y", "yaw", "t_pose")
Y_TOL = 1e-9  # m: how far a y may sit outside the table's extent (rounding)


def max_t_pose(key: dict) -> float:
    """The longest move time (s) a table of `key` can hold: MAX_TPOSE_S at full speed, longer at reduced
    velocity_scale or acceleration_scale."""
    scale = min(float(key.get("velocity_scale", 1.0)), float(key.get("acceleration_scale", 1.0)))
    return MAX_TPOSE_S / max(scale, 1e-6)


def line_points(
    frame: pd.DataFrame,
    y_range: Sequence[float],
    max_t: float = MAX_TPOSE_S,
    expected_y: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The (y, t_pose) points (m, s; NaN where unreachable) of a tpose.csv frame, checked.

    The contract columns and `reachable` (True/False) are there; iteration counts 0, 1, …; y is finite, strictly
    monotonic (as swept) and inside `y_range`, or equal to `expected_y` when given (a cached table's points);
    where reachable, the estimate and the actual time are finite in (0, max_t] and offset = actual − estimate;
    where unreachable, no time is recorded; at least one point is reachable.
    """
    missing = [c for c in (*LINE_COLUMNS, "reachable") if c not in frame.columns]
    if missing:
        raise ValueError(f"no column {', '.join(missing)}")
    if len(frame) < 2:
        raise ValueError(f"{len(frame)} points; a table needs at least 2")
    reachable = frame["reachable"]
    if reachable.dtype != bool and not (pd.api.types.is_integer_dtype(reachable) and reachable.isin([0, 1]).all()):
        raise ValueError("reachable is not True/False")
    ok = reachable.to_numpy(dtype=bool)
    num = {c: pd.to_numeric(frame[c], errors="coerce").to_numpy(dtype=float) for c in LINE_COLUMNS}
    if not np.array_equal(num["iteration"], np.arange(len(frame))):
        raise ValueError("iteration does not count 0, 1, 2, … row by row")
    y = num["y"]
    if not np.isfinite(y).all():
        raise ValueError("y is not a finite number in every row")
    steps = np.diff(y)
    if not ((steps > 0).all() or (steps < 0).all()):
        raise ValueError("y is not strictly increasing or decreasing (a repeated or out-of-order point)")
    lo, hi = min(y_range), max(y_range)
    if y.min() < lo - Y_TOL or y.max() > hi + Y_TOL:
        raise ValueError(f"y reaches {y.min():g} to {y.max():g}, outside the table's extent [{lo:g}, {hi:g}]")
    if expected_y is not None:
        if len(y) != len(expected_y) or not np.allclose(y, expected_y, rtol=0, atol=Y_TOL):
            raise ValueError(f"its y points are not the {len(expected_y)} the table is built on")
    for c in ("ik_time_wall", "ik_time_sim"):
        if not (np.isfinite(num[c]) & (num[c] >= 0)).all():
            raise ValueError(f"{c} is not a time ≥ 0 s in every row")
    t, estimate, offset = num["t_pose_actual"], num["t_pose_estimate"], num["offset"]
    if not ok.any():
        raise ValueError("no point is reachable")
    for name, v in (("t_pose_actual", t), ("t_pose_estimate", estimate)):
        good = np.isfinite(v) & (v > 0) & (v <= max_t)
        if not good[ok].all():
            bad = v[ok][~good[ok]][0]
            raise ValueError(f"{name} {bad:g} where reachable; expected a time in (0, {max_t:g}] s")
    if not np.allclose(offset[ok], t[ok] - estimate[ok], rtol=0, atol=1e-9):
        raise ValueError("offset is not t_pose_actual − t_pose_estimate")
    if np.isfinite(t[~ok]).any():
        raise ValueError("t_pose_actual recorded at a point marked unreachable")
    return y, np.where(ok, t, np.nan)


def plane_grid(
    frame: pd.DataFrame,
    xs: np.ndarray,
    ys: np.ndarray,
    yaws: np.ndarray,
    near: Sequence[tuple[int, int]],
    key: dict,
) -> TPosePlane:
    """The t_pose plane of a plane-*.csv frame, checked against the grid it is built on (xs, ys, yaws and the
    `near` cells measured): every grid point once, in order; t_pose NaN (unreachable) or a time in
    (0, max_t_pose(key)] s, and NaN off the measured cells; some point reachable."""
    missing = [c for c in PLANE_COLUMNS if c not in frame.columns]
    if missing:
        raise ValueError(f"no column {', '.join(missing)}")
    ix, iy, ik = np.meshgrid(range(len(xs)), range(len(ys)), range(len(yaws)), indexing="ij")
    if len(frame) != ix.size:
        raise ValueError(f"{len(frame)} rows; its grid has {ix.size} points")
    num = {c: pd.to_numeric(frame[c], errors="coerce").to_numpy(dtype=float) for c in PLANE_COLUMNS}
    for c, axis, index in (("x", xs, ix), ("y", ys, iy), ("yaw", yaws, ik)):
        if not np.allclose(num[c], np.asarray(axis)[index.ravel()], rtol=0, atol=1e-9):
            raise ValueError(f"its {c} values are not the grid's")
    if (frame["t_pose"].notna().to_numpy() & np.isnan(num["t_pose"])).any():
        raise ValueError("t_pose holds text where a time or nothing belongs")
    t = num["t_pose"].reshape(len(xs), len(ys), len(yaws))
    limit = max_t_pose(key)
    given = ~np.isnan(t)
    if not (np.isfinite(t[given]) & (t[given] > 0) & (t[given] <= limit)).all():
        raise ValueError(f"t_pose holds a value that is not a time in (0, {limit:g}] s")
    measured = np.zeros((len(xs), len(ys)), dtype=bool)
    for i, j in near:
        measured[i, j] = True
    if given[~measured].any():
        raise ValueError("t_pose recorded at a point out of the robot's reach")
    if not given.any():
        raise ValueError("no point is reachable")
    return TPosePlane(np.asarray(xs, dtype=float), np.asarray(ys, dtype=float), np.asarray(yaws, dtype=float), t, key)
