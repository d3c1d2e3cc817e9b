"""Shared drawing helpers: pyplot-free Figures, titles, the paper's reference lines, colours per failure reason."""

from __future__ import annotations

import matplotlib
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from dgrasp.failures import REASONS
from dgrasp.report.catalog import PAPER

DPI = 150


def new_figure(width: float = 7.0, height: float = 4.2, ncols: int = 1) -> tuple[Figure, list[Axes]]:
    """A constrained-layout Figure (inches) with `ncols` Axes side by side, grids on."""
    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    axes = [fig.add_subplot(1, ncols, i + 1) for i in range(ncols)]
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return fig, axes


def title(text: str, label: str = "") -> str:
    return f"{text} [{label}]" if label else text


def reference_line(ax: Axes, key: str, what: str = "", style: str = "--", color: str = "black") -> None:
    """A horizontal line at PAPER[key] with gid 'paper:<key>' and a legend entry naming its source."""
    ref = PAPER[key]
    name = f"{ref.who} {what}".strip()
    label = f"{name}: {ref.value:g} {ref.unit}".strip()
    ax.axhline(ref.value, ls=style, lw=1.2, color=color, gid=f"paper:{key}", label=label)


def mean_text(values: pd.Series, unit: str = "s") -> str:
    finite = values.dropna()
    return f"mean {finite.mean():.3f} {unit}" if len(finite) else "no data"


def groups(frame: pd.DataFrame, by: str) -> list[tuple[str, pd.DataFrame]]:
    """(label, rows) per distinct value of `by`, in order of first appearance."""
    return [(str(key), rows) for key, rows in frame.groupby(by, sort=False)]


def reason_order(reasons) -> list[str]:
    """`reasons` with the known ones first, in dgrasp.failures order, then unknown ones alphabetically."""
    reasons = list(reasons)
    return [r for r in REASONS if r in reasons] + sorted(r for r in reasons if r not in REASONS)


def reason_colour(reason: str):
    """A stable colour per failure reason (its place in dgrasp.failures; unknown reasons share the last)."""
    palette = matplotlib.colormaps["tab20"]
    i = REASONS.index(reason) if reason in REASONS else len(REASONS)
    return palette(i % 20)
