"""The tables of a batch, from journal records alone: trials.csv, examples.csv and summary.csv (with Wilson 95 %
intervals), and the summary as text for stdout."""

from __future__ import annotations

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


def summary_frame(trials: pd.DataFrame, points: Sequence[GridPoint]) -> pd.DataFrame:
    """summary.csv: one row per setting."""
    rows = []
    for i, point in enumerate(points):
        t = trials[trials["point"] == i] if len(trials) else trials
        n = len(t)
        ok = t[t["success"].astype(bool)] if n else t
        lo, hi = wilson_interval(len(ok), n)
        failures = t.loc[~t["success"].astype(bool), "failure_reason"].value_counts() if n else pd.Series(dtype=int)
        rows.append(
            {
                **point.values,
                "path": point.spec.path.type,
                "speed": point.spec.path.speed,
                "direction": getattr(point.spec.path, "direction", np.nan),
                "trials": n,
                "successes": len(ok),
                "success_rate": len(ok) / n if n else np.nan,
                "success_low95": lo,
                "success_high95": hi,
                "grasp_time_mean": ok["grasp_time"].mean() if len(ok) else np.nan,
                "grasp_time_std": ok["grasp_time"].std(ddof=1) if len(ok) > 1 else np.nan,
                "pred_error_mean": t["pred_error"].mean() if n else np.nan,
                "t_converged_mean": t["t_converged"].mean() if n else np.nan,
                "sim_s_total": t["sim_s"].sum() if n else np.nan,
                "wall_s_total": t["wall_s"].sum() if n else np.nan,
                "failures": "; ".join(f"{k}: {v}" for k, v in failures.items()),
                "config": point.config_hash,
            }
        )
    return pd.DataFrame(rows)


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
