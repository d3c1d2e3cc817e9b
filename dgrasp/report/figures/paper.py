"""The paper's figures from dgrasp's CSVs: Fig. 4–6 from a t_pose sweep (tpose.csv), Fig. 7 from trials.csv."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from dgrasp.report.catalog import with_settings
from dgrasp.report.figures.draw import groups, mean_text, new_figure, reference_line, title


def plot_tpose(tpose: pd.DataFrame, label: str = "") -> Figure:
    """Fig. 4: t_pose estimate and actual (s) against iteration, with the sweep's y (m) on a second axis."""
    fig, (ax,) = new_figure()
    it = tpose["iteration"]
    ax.plot(it, tpose["t_pose_estimate"], marker=".", label=f"estimate ({mean_text(tpose['t_pose_estimate'])})")
    ax.plot(it, tpose["t_pose_actual"], marker=".", label=f"actual ({mean_text(tpose['t_pose_actual'])})")
    reference_line(ax, "t_pose_mean", "mean")
    ax.set(xlabel="iteration", ylabel="t_pose (s)", title=title("Fig. 4 — t_pose: estimate and actual", label))
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    twin = ax.twinx()
    twin.plot(it, tpose["y"], color="0.6", lw=1, label="y of the grasp point")
    twin.set_ylabel("y (m)")
    ax.set_zorder(twin.get_zorder() + 1)  # the t_pose lines and the legend above the y line
    ax.patch.set_visible(False)
    handles = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
    ax.legend(handles=handles, loc="best", fontsize="small")
    return fig


def plot_offset(tpose: pd.DataFrame, label: str = "") -> Figure:
    """Fig. 5: offset = t_pose actual − estimate (s) against iteration."""
    fig, (ax,) = new_figure()
    ax.plot(tpose["iteration"], tpose["offset"], marker=".", label=f"dgrasp ({mean_text(tpose['offset'])})")
    reference_line(ax, "offset_mean", "mean")
    ax.set(
        xlabel="iteration",
        ylabel="offset: actual − estimate (s)",
        title=title("Fig. 5 — t_pose offset", label),
    )
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(loc="best", fontsize="small")
    return fig


def plot_ik_time(tpose: pd.DataFrame, label: str = "") -> Figure:
    """Fig. 6: IK solution time per sweep point (s): charged by the compute model (sim) and measured (wall)."""
    fig, (ax,) = new_figure()
    it = tpose["iteration"]
    ax.plot(it, tpose["ik_time_sim"], marker=".", label=f"sim, charged ({mean_text(tpose['ik_time_sim'])})")
    ax.plot(it, tpose["ik_time_wall"], marker=".", label=f"wall, measured ({mean_text(tpose['ik_time_wall'])})")
    reference_line(ax, "ik_time")
    ax.set(xlabel="iteration", ylabel="IK time per point (s)", title=title("Fig. 6 — IK solution time", label))
    ax.set_ylim(bottom=0)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(loc="best", fontsize="small")
    return fig


def plot_grasp_time(trials: pd.DataFrame, label: str = "") -> Figure:
    """Fig. 7: total grasp time (s) per trial, one series per setting; failed trials marked × at 0 s."""
    trials = with_settings(trials)
    fig, (ax,) = new_figure()
    for setting, rows in groups(trials, "setting"):
        ok = rows["success"].astype(bool)
        times = rows["grasp_time"].where(ok)
        text = f"{setting} ({mean_text(times)}, {int(ok.sum())}/{len(rows)} grasped)"
        line = ax.plot(rows["trial"], times, marker="o", ms=4, label=text)[0]
        if (~ok).any():
            ax.scatter(rows.loc[~ok, "trial"], np.zeros(int((~ok).sum())), marker="x", color=line.get_color())
    reference_line(ax, "grasp_time")
    reference_line(ax, "peer_grasp_time", style=":", color="0.4")
    ax.set(xlabel="trial", ylabel="grasp time (s)", title=title("Fig. 7 — grasp time per trial (× failed)", label))
    ax.set_ylim(bottom=0)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(loc="best", fontsize="small")
    return fig
