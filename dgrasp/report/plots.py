"""Figures from run folders' CSVs alone: the paper's Fig. 4–7 and ours, as PNG (150 dpi) and PDF.

The figures are drawn by `dgrasp.report.figures` (one function per figure, DataFrames in, a Figure out); run discovery,
labels and the paper's numbers are `dgrasp.report.catalog`. This module plans which figures the sources allow
(`figure_plan`), names their files, and saves them byte-stable (fixed metadata) through atomic writes.
Figures are `matplotlib.figure.Figure`s (no pyplot, so no global figure registry and no GUI backend).
"""

from __future__ import annotations

import io
import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from dgrasp.files import atomic_write_bytes
from dgrasp.report.catalog import (
    PAPER,
    PAPER_PATH,
    PAPER_SPEED,
    NoResultsError,
    Source,
    combine,
    compute_cost_table,
    find_sources,
    forgetting_table,
    horizon_columns,
    is_compute_cost,
    paper_rows,
    read_table,
    setting_labels,
)
from dgrasp.report.figures.draw import DPI
from dgrasp.report.figures.paper import plot_grasp_time, plot_ik_time, plot_offset, plot_tpose
from dgrasp.report.figures.studies import (
    failure_counts,
    plot_compute_cost,
    plot_failure_reasons,
    plot_pred_error_vs_horizon,
    plot_success_vs_forgetting,
    plot_success_vs_speed,
    plot_trial_topdown,
)

__all__ = [  # the figure API, and the catalog names `dgrasp plot` callers already use
    "DPI",
    "MAX_SERIES",
    "PAPER",
    "PAPER_PATH",
    "PAPER_SPEED",
    "NoResultsError",
    "Source",
    "combine",
    "failure_counts",
    "figure_bytes",
    "figure_plan",
    "figure_stems",
    "find_sources",
    "plot_all",
    "plot_compute_cost",
    "plot_failure_reasons",
    "plot_grasp_time",
    "plot_ik_time",
    "plot_offset",
    "plot_pred_error_vs_horizon",
    "plot_success_vs_forgetting",
    "plot_success_vs_speed",
    "plot_tpose",
    "plot_trial_topdown",
    "read_table",
    "save_figure",
    "setting_labels",
]

MAX_SERIES = 6  # at most this many settings in one line plot; more are dropped (Fig. 7) or pooled per path
PNG_METADATA = {"Software": None}
PDF_METADATA = {"Creator": None, "Producer": None, "CreationDate": None}
Plan = list[tuple[str, Callable[[], Figure]]]


def figure_bytes(fig: Figure, fmt: str) -> bytes:
    """`fig` rendered as PNG (150 dpi) or PDF with fixed metadata, so the same figure gives the same bytes; the page
    grows to hold what sticks out of the figure (a legend wider than it)."""
    buffer = io.BytesIO()
    metadata = PNG_METADATA if fmt == "png" else PDF_METADATA
    fig.savefig(buffer, format=fmt, dpi=DPI, metadata=metadata, bbox_inches="tight")
    return buffer.getvalue()


def save_figure(fig: Figure, stem: str | Path) -> list[Path]:
    """Write `stem`.png and `stem`.pdf atomically; return both paths.

    The layout computed for the PNG is then fixed (layout engine 'none'), so the PDF has the same layout (its tight
    bounding box is measured by one more draw).
    """
    stem = Path(stem)
    written = []
    for fmt in ("png", "pdf"):
        path = stem.parent / f"{stem.name}.{fmt}"
        atomic_write_bytes(path, figure_bytes(fig, fmt))
        fig.set_layout_engine("none")
        written.append(path)
    return written


def plot_all(sources: Sequence[Source], out_dir: str | Path, workers: int = 1) -> list[Path]:
    """Draw every figure the sources allow into `out_dir`; return the files written (PNG and PDF per figure), in
    the plan's order. With `workers` > 1, forked processes draw every workers-th figure each (the same bytes)."""
    out_dir = Path(out_dir)
    plan = figure_plan(sources)
    workers = max(1, min(workers, len(plan)))
    if workers == 1 or "fork" not in multiprocessing.get_all_start_methods():
        workers, shares = 1, [_draw_figures(plan, out_dir, 0, 1)]
    else:
        shares = _forked_shares(plan, out_dir, workers)
    per_figure = [shares[i % workers][i // workers] for i in range(len(plan))]
    return [path for paths in per_figure for path in paths]


_PLAN: Plan | None = None  # the plan the forked workers inherit: nothing is pickled but a share's index


def _forked_shares(plan: Plan, out_dir: Path, n: int) -> list[list[list[Path]]]:
    """Each of n forked workers draws its share of the plan (_draw_figures); a dead worker raises, never hangs."""
    global _PLAN
    _PLAN = plan
    try:
        with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("fork")) as pool:
            return list(pool.map(_forked_share, [out_dir] * n, range(n), [n] * n))
    finally:
        _PLAN = None


def _forked_share(out_dir: Path, k: int, n: int) -> list[list[Path]]:
    return _draw_figures(_PLAN, out_dir, k, n)


def _draw_figures(plan: Plan, out_dir: Path, k: int, n: int) -> list[list[Path]]:
    """Figures k, k + n, k + 2n, ... of the plan; the files of each."""
    out = []
    for stem, draw in plan[k::n]:
        fig = draw()
        out.append(save_figure(fig, out_dir / stem))
        fig.clear()  # pyplot-free figures need no close; clearing frees the artists at once
    return out


def figure_stems(sources: Sequence[Source]) -> list[str]:
    """The file stems `plot_all` writes for `sources`, in order, without drawing anything."""
    return [stem for stem, _ in figure_plan(sources)]


def figure_plan(sources: Sequence[Source]) -> Plan:
    """(file stem, drawing function) for every figure the sources allow, in a stable order.

    Fig. 4–6 per tpose source (the label in the name when there are several); Fig. 7 from the trials on the
    paper's geometry if any, else all, at most MAX_SERIES settings; the success and failure plots over all
    summaries; prediction error over all trials (pooled per path type beyond MAX_SERIES settings); the
    compute-cost figure when a run's grid varies planner.ik_call_s (such runs are left out of the general
    figures); one top-down view per run with example trials.
    """
    plan: Plan = []
    tposes = [s for s in sources if s.tpose is not None]
    for s in tposes:
        suffix = f"_{s.slug}" if len(tposes) > 1 else ""
        plan += [
            (f"fig4_tpose{suffix}", partial(plot_tpose, s.tpose, s.display)),
            (f"fig5_offset{suffix}", partial(plot_offset, s.tpose, s.display)),
            (f"fig6_ik_time{suffix}", partial(plot_ik_time, s.tpose, s.display)),
        ]
    general = [s for s in sources if not is_compute_cost(s)]
    plan += _trial_plan(combine(general, "trials"))
    summary = combine(general, "summary")
    if summary is not None:
        plan.append(("success_vs_speed", partial(plot_success_vs_speed, summary)))
        plan.append(("failure_reasons", partial(plot_failure_reasons, summary)))
    cost = compute_cost_table(sources)
    if cost is not None:
        plan.append(("compute_cost", partial(plot_compute_cost, cost)))
    forgetting = forgetting_table(sources)
    if forgetting is not None:
        plan.append(("success_vs_forgetting", partial(plot_success_vs_forgetting, forgetting)))
    for s in sources:
        plan += _topdown_plan(s)
    return plan


def _trial_plan(trials: pd.DataFrame | None) -> Plan:
    """Fig. 7 and the prediction-error figure from the combined trials (none without trials)."""
    if trials is None:
        return []
    plan: Plan = [("fig7_grasp_time", partial(plot_grasp_time, *_fig7_trials(trials)))]
    if _has_horizon_errors(trials):
        by = next((b for b in ("setting", "family", "path") if trials[b].nunique() <= MAX_SERIES), "path")
        plan.append(("pred_error_vs_horizon", partial(plot_pred_error_vs_horizon, trials, by)))
    return plan


def _has_horizon_errors(trials: pd.DataFrame) -> bool:
    columns = [c for _, c in horizon_columns(trials)]
    return bool(columns) and bool(trials[columns].notna().to_numpy().any())


def _fig7_trials(trials: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    """Fig. 7's trials (those on the paper's geometry if any, else all; at most MAX_SERIES settings) and a title
    note."""
    chosen = paper_rows(trials)
    note = f"the paper's geometry, {PAPER_PATH} {PAPER_SPEED:g} m/s"
    if chosen.empty:
        chosen, note = trials, "all settings"
    settings = list(dict.fromkeys(chosen["setting"]))
    if len(settings) > MAX_SERIES:
        note = f"first {MAX_SERIES} of {len(settings)} settings"
        chosen = chosen[chosen["setting"].isin(settings[:MAX_SERIES])]
    return chosen, note


def _topdown_plan(source: Source) -> Plan:
    """trial_topdown_<slug>: the example trial of the source's setting nearest the paper's speed."""
    if source.examples is None:
        return []
    points = list(dict.fromkeys(source.examples["point"].astype(int)))
    labels = {}
    if source.summary is not None:
        labels = dict(enumerate(setting_labels(source.summary, True, source)))
    point = _representative_point(source, points)
    title = labels.get(point, source.display)
    return [(f"trial_topdown_{source.slug}", partial(plot_trial_topdown, source.examples, point, title))]


def _representative_point(source: Source, points: list[int]) -> int:
    """The setting a run's top-down figure shows: the first whose example trial re-planned after a detected
    change, else the one nearest the paper's speed, else the first."""
    kinds = source.examples.groupby("point")["kind"].agg(set)
    eventful = [p for p in points if {"detected", "replan"} <= kinds.get(p, set())]
    if eventful:
        return eventful[0]
    if source.summary is None or "speed" not in source.summary.columns:
        return points[0]
    speed = source.summary["speed"].astype(float)
    candidates = [p for p in points if p < len(speed)]
    if not candidates:
        return points[0]
    return min(candidates, key=lambda p: (abs(speed.iloc[p] - PAPER_SPEED), p))
