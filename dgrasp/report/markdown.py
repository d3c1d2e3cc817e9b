"""Markdown and number formatting for the results README: tables, rates with their Wilson intervals, means."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from dgrasp.report.catalog import Reference, wilson_interval

NO_DATA = "—"


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub markdown table; '|' inside cells is escaped."""

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(str(c).replace("|", r"\|") for c in cells) + " |"

    return "\n".join([line(header), line(["---"] * len(header)), *(line(r) for r in rows)])


def num(value: Any, digits: int) -> str:
    """`value` with `digits` decimals, or NO_DATA when it is None, NaN or not a number."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        return NO_DATA
    return f"{value:.{digits}f}" if math.isfinite(value) else NO_DATA


def text(value: Any, empty: str) -> str:
    """`value` as text, or `empty` for NaN, None and ''."""
    return value if isinstance(value, str) and value.strip() else empty


def interval(row: Mapping[str, Any]) -> tuple[float, float]:
    """A summary row's Wilson 95 % interval: its success_low95/high95 columns, else computed from the counts."""
    low, high = float(row.get("success_low95", math.nan)), float(row.get("success_high95", math.nan))
    if math.isfinite(low) and math.isfinite(high):
        return low, high
    return wilson_interval(int(row["successes"]), int(row["trials"]))


def rate_text(successes: int, trials: int, bounds: tuple[float, float] | None = None) -> str:
    """'24/25 = 0.96 [0.80, 0.99]': the count, the rate and its Wilson 95 % interval (given, or computed)."""
    if trials == 0:
        return NO_DATA
    low, high = bounds if bounds is not None else wilson_interval(successes, trials)
    return f"{successes}/{trials} = {successes / trials:.2f} [{low:.2f}, {high:.2f}]"


def row_rate(row: Mapping[str, Any]) -> str:
    """rate_text of a summary row."""
    return rate_text(int(row["successes"]), int(row["trials"]), interval(row))


def mean_std(mean: Any, std: Any) -> str:
    """'2.40 ± 0.11' (s), '2.40' without a std, NO_DATA without a mean."""
    mean_s, std_s = num(mean, 2), num(std, 2)
    if mean_s == NO_DATA:
        return NO_DATA
    return f"{mean_s} ± {std_s}" if std_s != NO_DATA else mean_s


def reference_text(ref: Reference) -> str:
    """'0.87–0.93 at 0.05 m/s', '7.2 s at 0.1 m/s'."""
    span = f"{ref.low:g}–{ref.high:g}" if ref.low is not None else f"{ref.value:g}"
    unit = f" {ref.unit}" if ref.unit else ""
    at = f" at {ref.speed:g} m/s" if ref.speed is not None else ""
    return f"{span}{unit}{at}"


def settings_table(summary) -> str:
    """One row per summary row: run, setting, trials, success [95 % CI], grasp time, prediction error, failures."""
    rows = [
        (
            r["source"],
            r["setting"],
            str(int(r["trials"])),
            row_rate(r),
            mean_std(r.get("grasp_time_mean"), r.get("grasp_time_std")),
            num(float(r.get("pred_error_mean", math.nan)) * 1000, 1),
            text(r.get("failures"), "none"),
        )
        for _, r in summary.iterrows()
    ]
    header = ("run", "setting", "trials", "success [95 % CI]", "grasp time (s)", "pred. error (mm)", "failures")
    return markdown_table(header, rows)
