"""The tables of a batch, from journal records alone: trials.csv, examples.csv and summary.csv (with Wilson 95 %
intervals), and the summary as text for stdout."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np
import pandas as pd

from dgrasp.spec.grid import GridPoint
from dgrasp.stats import wilson_interval

SUMMARY_WALL_CLOCK_COLUMNS = ("wall_s_total",)  # summary.csv's columns of wall time (s)


def wall_clock_columns() -> dict[str, tuple[str, ...]]:
    """Every run-folder file's columns of wall time (s), which differ between identical runs (the rest are equal bit
    for bit): each file's own constant, gathered here for the documents and the determinism tests."""
    from dgrasp.tpose.sweep import WALL_CLOCK_COLUMNS as TPOSE
    from dgrasp.trial.recorder import WALL_CLOCK_COLUMNS as TRIALS

    return {"trials.csv": TRIALS, "summary.csv": SUMMARY_WALL_CLOCK_COLUMNS, "tpose.csv": TPOSE}


def trials_frame(records: list[dict], points: Sequence[GridPoint]) -> pd.DataFrame:
    """trials.csv: one row per trial, sorted by setting (grid order) and trial; grid keys as leading columns."""
    order = {p.config_hash: i for i, p in enumerate(points)}
    grid_keys = list(points[0].values) if points else []
    rows = []
    for r in records:
        if r["config"] not in order:
            continue
        rows.append({"point": order[r["config"]], **{k: r["grid"].get(k) for k in grid_keys}, **r["row"]})
    if not rows:
        return pd.DataFrame()
    frame = pd.DataFrame(rows).drop_duplicates(["point", "trial"], keep="last")
    frame = frame.sort_values(["point", "trial"], kind="stable").reset_index(drop=True)
    return frame


EXAMPLE_COLUMNS = ["point", "trial", "kind", "t", "x", "y", "feasible"]


def examples_frame(records: list[dict], points: Sequence[GridPoint]) -> pd.DataFrame:
    """examples.csv: the geometry of one trial per setting (for the top-down plot)."""
    order = {p.config_hash: i for i, p in enumerate(points)}
    rows = [
        (order[r["config"]], r["trial"], *item)
        for r in records
        if r.get("example") and r["config"] in order
        for item in r["example"]
    ]
    frame = pd.DataFrame(rows, columns=EXAMPLE_COLUMNS)
    return frame.sort_values(["point", "trial"], kind="stable").reset_index(drop=True)


STAT_COLUMNS = ("grasp_time", "pred_error", "t_converged", "sim_s", "wall_s")


def summary_frame(trials: pd.DataFrame, points: Sequence[GridPoint]) -> pd.DataFrame:
    """summary.csv: one row per setting, from one pass over the trials (sorted into settings once; each statistic
    on the setting's own slice, as pandas computes it: NaN skipped, the two-pass ddof-1 standard deviation)."""
    bounds, cols, success, reasons = _by_setting(trials, len(points))
    rows = []
    for i, point in enumerate(points):
        cut = slice(bounds[i], bounds[i + 1])
        n = cut.stop - cut.start
        ok = success[cut]
        k = int(ok.sum())
        lo, hi = wilson_interval(k, n)
        grasp = cols["grasp_time"][cut][ok] if n else np.empty(0)
        failures = _counts(reasons[cut][~ok]) if k < n else {}
        rows.append(
            {
                **point.values,
                "path": point.spec.path.type,
                "speed": point.spec.path.speed,
                "direction": getattr(point.spec.path, "direction", np.nan),
                "trials": n,
                "successes": k,
                "success_rate": k / n if n else np.nan,
                "success_low95": lo,
                "success_high95": hi,
                "grasp_time_mean": _mean(grasp) if k else np.nan,
                "grasp_time_std": _std(grasp) if k > 1 else np.nan,
                "pred_error_mean": _mean(cols["pred_error"][cut]) if n else np.nan,
                "t_converged_mean": _mean(cols["t_converged"][cut]) if n else np.nan,
                "sim_s_total": _sum(cols["sim_s"][cut]) if n else np.nan,
                "wall_s_total": _sum(cols["wall_s"][cut]) if n else np.nan,
                "failures": "; ".join(f"{k}: {v}" for k, v in failures.items()),
                "config": point.config_hash,
            }
        )
    return pd.DataFrame(rows)


def _by_setting(trials: pd.DataFrame, settings: int):
    """The trials sorted by setting (stable: each setting's trials in file order): the slice bounds of each
    setting, the STAT_COLUMNS as float arrays, success as bool, and failure_reason."""
    if not len(trials):
        empty = np.empty(0)
        return np.zeros(settings + 1, dtype=int), dict.fromkeys(STAT_COLUMNS, empty), empty.astype(bool), empty
    order = np.argsort(trials["point"].to_numpy(), kind="stable")
    point = trials["point"].to_numpy()[order]
    bounds = np.searchsorted(point, np.arange(settings + 1))
    cols = {c: np.ascontiguousarray(trials[c].to_numpy(dtype=float)[order]) for c in STAT_COLUMNS}
    success = trials["success"].astype(bool).to_numpy()[order]
    return bounds, cols, success, trials["failure_reason"].to_numpy(dtype=object)[order]


def _counts(reasons: np.ndarray) -> dict[str, int]:
    """Each reason's count, most frequent first, ties in order of first appearance (as pandas' value_counts)."""
    counts = Counter(reasons)
    return dict(sorted(counts.items(), key=lambda item: -item[1]))


def _sum(v: np.ndarray) -> float:
    """pandas' Series.sum(): NaN counted as 0."""
    return float(np.where(np.isnan(v), 0.0, v).sum()) if np.isnan(v).any() else float(v.sum())


def _mean(v: np.ndarray) -> float:
    """pandas' Series.mean(): the mean of the values that are not NaN (NaN if none)."""
    count = int((~np.isnan(v)).sum())
    return _sum(v) / count if count else np.nan


def _std(v: np.ndarray) -> float:
    """pandas' Series.std(ddof=1): two passes over the values that are not NaN (NaN if fewer than 2)."""
    mask = np.isnan(v)
    count = int((~mask).sum())
    if count <= 1:
        return np.nan
    filled = np.where(mask, 0.0, v)
    sqr = (filled.sum() / count - filled) ** 2
    return float(np.sqrt(np.where(mask, 0.0, sqr).sum() / (count - 1)))


def summary_text(summary: pd.DataFrame) -> str:
    """The summary table for stdout."""
    cols = [
        c
        for c in summary.columns
        if c
        not in (
            "config",
            "sim_s_total",
            *SUMMARY_WALL_CLOCK_COLUMNS,
            "success_low95",
            "success_high95",
            "t_converged_mean",
            "direction",
        )
    ]
    view = summary[cols].copy()
    view.insert(
        view.columns.get_loc("success_rate") + 1,
        "95% CI",
        [f"[{lo:.2f}, {hi:.2f}]" for lo, hi in zip(summary["success_low95"], summary["success_high95"], strict=True)],
    )
    return view.to_string(index=False, float_format=lambda v: f"{v:.3f}")
