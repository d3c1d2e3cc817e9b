"""dgrasp's own figures: success against speed, prediction error against horizon, failure reasons, one trial seen
from above, and the compute-cost study (success and grasp time against the sim time charged per IK solve)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from dgrasp.report.catalog import PAPER, horizon_columns, with_settings
from dgrasp.report.figures.draw import groups, new_figure, reason_colour, reason_order, title


def _trials_text(trials: pd.Series) -> str:
    """'n=25' when every point has 25 trials, else 'n=10–25'."""
    low, high = int(trials.min()), int(trials.max())
    return f"n={low}" if low == high else f"n={low}–{high}"


def _wilson_bars(ax: Axes, x, rows: pd.DataFrame, **style) -> None:
    """Success rate against `x` with the rows' Wilson 95 % interval as asymmetric error bars."""
    rate = rows["success_rate"].to_numpy(float)
    err = np.vstack([rate - rows["success_low95"].to_numpy(float), rows["success_high95"].to_numpy(float) - rate])
    ax.errorbar(x, rate, yerr=np.clip(err, 0, None), capsize=3, **style)


def plot_success_vs_speed(summary: pd.DataFrame, label: str = "") -> Figure:
    """Success rate against object speed (m/s), one series per run family, with Wilson 95 % intervals."""
    summary = with_settings(summary)
    speeds = summary.groupby("family")["speed"].transform("nunique")
    if (speeds > 1).any():  # speed sweeps only; single-speed settings (ablations) are in the README table
        summary = summary[speeds > 1]
    fig, (ax,) = new_figure(9.0, 4.6)
    markers = "osD^vP"
    for i, (family, rows) in enumerate(groups(summary.sort_values("speed", kind="stable"), "family")):
        text = f"{family} ({_trials_text(rows['trials'])})"
        _wilson_bars(ax, rows["speed"], rows, marker=markers[i % len(markers)], label=text)
    paper, peer = PAPER["success"], PAPER["peer_success"]
    ax.plot(
        [paper.speed],
        [paper.value],
        marker="*",
        ms=14,
        ls="none",
        color="black",
        gid="paper:success",
        label=f"{paper.who}: {paper.value:g} at {paper.speed:g} m/s (24/25)",
    )
    ax.errorbar(
        [peer.speed],
        [peer.value],
        yerr=[[peer.value - peer.low], [peer.high - peer.value]],
        marker="D",
        ls="none",
        capsize=3,
        color="0.45",
        label=f"{peer.who}: {peer.low:g}–{peer.high:g} at {peer.speed:g} m/s",
    )
    ax.set(
        xlabel="object speed (m/s)",
        ylabel="success rate",
        ylim=(0, 1.05),
        title=title("Success rate against speed (95 % Wilson intervals)", label),
    )
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncols=2, fontsize="small")
    return fig


def plot_pred_error_vs_horizon(trials: pd.DataFrame, by: str = "setting", label: str = "") -> Figure:
    """Prediction error (mm) against horizon (s): mean over trials per `by` group, band from 25 % to 75 %."""
    trials = with_settings(trials)
    columns = horizon_columns(trials)
    horizons = [h for h, _ in columns]
    names = [c for _, c in columns]
    fig, (ax,) = new_figure(9.0, 4.4)
    for group, rows in groups(trials, by):
        errors_mm = rows[names].astype(float) * 1000
        line = ax.plot(horizons, errors_mm.mean(), marker="o", label=f"{group} (n={len(rows)})")[0]
        lo, hi = errors_mm.quantile(0.25), errors_mm.quantile(0.75)
        ax.fill_between(horizons, lo.to_numpy(float), hi.to_numpy(float), color=line.get_color(), alpha=0.15)
    ax.set(
        xlabel="prediction horizon (s)",
        ylabel="prediction error (mm)",
        title=title("Prediction error against horizon (mean; band 25–75 %)", label),
    )
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    return fig


def parse_failures(text) -> dict[str, int]:
    """summary.csv's `failures` text to counts: 'missed: 1; dropped: 2' -> {'missed': 1, 'dropped': 2}."""
    if not isinstance(text, str):
        return {}
    pairs = (part.rpartition(":") for part in text.split(";") if part.strip())
    return {reason.strip(): int(float(n)) for reason, _, n in pairs if reason.strip()}


def failure_counts(summary: pd.DataFrame) -> pd.DataFrame:
    """Failed trials per setting (rows) and reason (columns: dgrasp.failures order, then unknown reasons)."""
    summary = with_settings(summary)
    parsed = [parse_failures(text) for text in summary.get("failures", pd.Series([""] * len(summary)))]
    counts = pd.DataFrame(parsed, index=summary["setting"].to_numpy()).fillna(0).astype(int)
    return counts.reindex(columns=reason_order(counts.columns))


def plot_failure_reasons(summary: pd.DataFrame, label: str = "") -> Figure:
    """Failed trials per setting (horizontal bars, one row per setting, top to bottom), stacked by reason
    (counts); each bar is labelled failures/trials."""
    summary = with_settings(summary)
    counts = failure_counts(summary)
    fig, (ax,) = new_figure(width=10.0, height=max(3.0, 0.26 * len(counts) + 1.6))
    y = np.arange(len(counts))
    left = np.zeros(len(counts))
    for reason in counts.columns:
        ax.barh(y, counts[reason], left=left, label=reason, color=reason_colour(reason))
        left += counts[reason].to_numpy()
    for yi, failed, total in zip(y, left, summary["trials"], strict=True):
        ax.text(failed, yi, f" {int(failed)}/{int(total)}", ha="left", va="center", fontsize="small")
    ax.set_yticks(y, counts.index, fontsize="small")
    ax.invert_yaxis()  # the first setting on top, as in the README's tables
    ax.set(xlabel="failed trials (count)", title=title("Failure reasons per setting", label))
    ax.set_xlim(0, max(1.0, float(left.max(initial=0))) * 1.15)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if len(counts.columns):
        ax.legend(loc="lower right", fontsize="small")
    return fig


def _candidates(ax: Axes, candidates: pd.DataFrame) -> None:
    """IK candidates: feasible ○ (green), infeasible × (red), counted in the legend."""
    feasible = candidates["feasible"].astype(bool)
    if feasible.any():
        good = candidates[feasible]
        text = f"feasible candidates ({len(good)})"
        ax.scatter(good["x"], good["y"], marker="o", facecolors="none", edgecolors="tab:green", s=40, label=text)
    if (~feasible).any():
        bad = candidates[~feasible]
        ax.scatter(bad["x"], bad["y"], marker="x", color="tab:red", s=30, label=f"infeasible candidates ({len(bad)})")


def plot_trial_topdown(examples: pd.DataFrame, point: int | None = None, label: str = "") -> Figure:
    """Top-down view (m, table frame) of one trial: true path, observations, the prediction at the decision,
    the IK candidates (feasible ○, infeasible ×), the chosen intercept, and the object and gripper at the grasp;
    where the speed changed, where the predictor detected it, and each re-plan with its prediction."""
    point = int(examples["point"].iloc[0]) if point is None else point
    rows = examples[examples["point"] == point]
    kind = {k: rows[rows["kind"] == k] for k in rows["kind"].unique()}
    empty = rows.iloc[:0]
    fig, (ax,) = new_figure(width=6.5, height=6.0)
    if len(truth := kind.get("truth", empty)):
        ax.plot(truth["x"], truth["y"], color="0.55", lw=1.2, label="true path")
    if len(obs := kind.get("observation", empty)):
        ax.scatter(obs["x"], obs["y"], s=6, color="tab:blue", label=f"observations ({len(obs)})")
    if len(pred := kind.get("prediction", empty)):
        ax.plot(pred["x"], pred["y"], ls="--", color="tab:orange", label="prediction at decision")
    if len(again := kind.get("replan_prediction", empty)):
        ax.plot(again["x"], again["y"], ls=":", color="tab:red", label="prediction at re-plan")
    _candidates(ax, kind.get("candidate", empty))
    for name, marker, size, color, text in (
        ("change", "X", 110, "tab:red", "speed changes"),
        ("detected", "v", 80, "tab:cyan", "change detected"),
        ("replan", "D", 70, "tab:pink", "object when re-planning"),
        ("chosen", "*", 180, "gold", "chosen intercept"),
        ("object", "s", 60, "tab:purple", "object at grasp"),
        ("gripper", "P", 60, "black", "gripper at grasp"),
    ):
        if len(at := kind.get(name, empty)):
            ax.scatter(at["x"], at["y"], marker=marker, s=size, color=color, edgecolors="black", label=text, zorder=3)
    if len(base := kind.get("robot", empty)):
        bx, by = float(base["x"].iloc[0]), float(base["y"].iloc[0])
        ax.scatter([bx], [by], marker="^", s=80, color="0.3", label="robot base")
        ax.annotate("robot", (bx, by), xytext=(6, -12), textcoords="offset points", fontsize="small")
    ax.set_aspect("equal", adjustable="datalim")
    trial = int(rows["trial"].iloc[0]) if len(rows) else -1
    ax.set(
        xlabel="x (m), away from the robot",
        ylabel="y (m), across",
        title=title(f"Top-down view of trial {trial}", label),
    )
    ax.legend(loc="best", fontsize="small")
    return fig


def plot_compute_cost(table: pd.DataFrame, label: str = "") -> Figure:
    """The compute-cost study (a `catalog.compute_cost_table`): success rate with Wilson 95 % intervals (left) and
    mean grasp time ± std (s, right) against the sim time charged per IK solve (s, log axis), one line per series.

    A dotted vertical line marks the paper's mean IK solve time (gid 'paper:ik_time')."""
    fig, (rate_ax, time_ax) = new_figure(11.0, 4.6, ncols=2)
    markers = "osD^vP"
    for i, (series, rows) in enumerate(groups(table, "series")):
        style = {"marker": markers[i % len(markers)], "label": f"{series} ({_trials_text(rows['trials'])})"}
        _wilson_bars(rate_ax, rows["ik_call_s"], rows, **style)
        std = rows["grasp_time_std"].astype(float).fillna(0) if "grasp_time_std" in rows else None
        time_ax.errorbar(rows["ik_call_s"], rows["grasp_time_mean"].astype(float), yerr=std, capsize=3, **style)
    ik = PAPER["ik_time"]
    for ax in (rate_ax, time_ax):
        ax.axvline(ik.value, ls=":", color="black", gid="paper:ik_time", label=f"{ik.who} IK solve: {ik.value:g} s")
        ax.set_xscale("log")
        ax.set_xlabel("sim time charged per IK solve (s, log)")
    rate_ax.set(ylabel="success rate", ylim=(0, 1.05), title=title("Success rate (95 % Wilson intervals)", label))
    time_ax.set(ylabel="grasp time (s), successful trials", title=title("Grasp time (mean ± std)", label))
    time_ax.set_ylim(bottom=0)
    fig.legend(*rate_ax.get_legend_handles_labels(), loc="outside lower center", ncols=2, fontsize="small")
    return fig


def plot_success_vs_forgetting(table: pd.DataFrame, label: str = "") -> Figure:
    """Success rate (Wilson 95 % intervals) against the forgetting factor λ in effect (memory_s converted at the
    observer's rate), one panel per speed profile, one line per controller, memory key (lam, memory_s) and
    change detector (off, cusum)."""
    profiles = list(dict.fromkeys(table["profile"]))
    fig, axes = new_figure(max(8.0, 3.4 * len(profiles) + 1.0), 4.8, ncols=len(profiles))
    styles = {("lam", "off"): ("o", "-"), ("lam", "cusum"): ("s", "-"), ("memory_s", "off"): ("^", "--")}
    for ax, profile in zip(axes, profiles, strict=True):
        rows = table[table["profile"] == profile]
        for (controller, memory, detector), line in rows.groupby(["controller", "memory", "detector"], sort=False):
            marker, ls = styles.get((memory, detector), ("D", "--"))
            line = line.sort_values("lam")
            text = f"{controller}, {memory}, detector {detector} ({_trials_text(line['trials'])})"
            _wilson_bars(ax, line["lam"], line, marker=marker, ls=ls, label=text)
        ax.set(xlabel="forgetting factor λ in effect", ylim=(0, 1.05), title=profile)
    axes[0].set_ylabel("success rate")
    fig.suptitle(title("Success against λ per speed profile (95 % Wilson intervals)", label))
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=2, fontsize="small")
    return fig
