"""dgrasp beside the paper, like for like: verdicts (ahead / comparable / behind) for the t_pose sweeps on the
paper's sweep geometry and the settings on the paper's geometry, and what the trial counts can tell."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import pandas as pd

from dgrasp.report.catalog import (
    PAPER,
    PAPER_TRIALS,
    Source,
    combine,
    paper_rows,
    sweep_geometry,
    trials_to_exceed,
    wilson_interval,
)
from dgrasp.report.catalog.labels import GEOMETRY_PAPER
from dgrasp.report.markdown import NO_DATA, interval, mean_std, num, row_rate

TOLERANCE = 0.10  # a time within ±10 % of the paper's is "comparable"
COMPARABLE, AHEAD, BEHIND, NO_VERDICT = "comparable", "ahead", "behind", "no data"


@dataclass(frozen=True)
class Comparison:
    """One row of the paper table (all text): the quantity, the setting or sweep, the paper's value, dgrasp's, and
    the verdict."""

    quantity: str
    setting: str
    paper: str
    measured: str
    verdict: str


def time_verdict(measured: float, paper: float, tolerance: float = TOLERANCE) -> str:
    """'comparable' within ±tolerance (relative) of `paper`, else 'ahead' (shorter) or 'behind' (longer)."""
    if not math.isfinite(measured):
        return NO_VERDICT
    if abs(measured - paper) <= tolerance * abs(paper):
        return COMPARABLE
    return AHEAD if measured < paper else BEHIND


def rate_verdict(successes: int, trials: int, paper: float, bounds: tuple[float, float] | None = None) -> str:
    """'comparable' when `paper` lies inside the Wilson 95 % interval of successes/trials, else ahead/behind."""
    if trials == 0:
        return NO_VERDICT
    low, high = bounds if bounds is not None else wilson_interval(successes, trials)
    if low <= paper <= high:
        return COMPARABLE
    return AHEAD if low > paper else BEHIND


def _pct(rate: float) -> str:
    """0.96 -> '96 %'."""
    return f"{rate * 100:.3g} %"


def _mean(values: pd.Series) -> float:
    return float(values.mean()) if len(values) else math.nan


def tpose_comparisons(tpose: pd.DataFrame, label: str = "") -> list[Comparison]:
    """t_pose mean, offset mean/max and IK time of one sweep against the paper's."""
    actual = tpose["t_pose_actual"].dropna()
    offset = tpose["offset"].dropna()
    wall, sim = tpose["ik_time_wall"].dropna(), tpose["ik_time_sim"].dropna()
    t_pose, off, ik = PAPER["t_pose_mean"], PAPER["offset_mean"], PAPER["ik_time"]
    offset_max = offset.abs().max() if len(offset) else math.nan
    return [
        Comparison(
            "t_pose mean (s)",
            label,
            f"{t_pose.value:.2f}",
            f"{num(actual.mean(), 2)} ({len(actual)} of {len(tpose)} points reachable)",
            time_verdict(_mean(actual), t_pose.value),
        ),
        Comparison(
            "t_pose offset, actual − estimate: mean / max (s)",
            label,
            f"{off.value:.3f} / {NO_DATA}",
            f"{num(offset.mean(), 3)} / {num(offset_max, 3)}",
            time_verdict(abs(_mean(offset)), off.value),
        ),
        Comparison(
            "IK time per point (s)",
            label,
            f"{ik.value:.3f}",
            f"{num(wall.mean(), 3)} measured (wall); {num(sim.mean(), 3)} charged (sim)",
            time_verdict(_mean(wall), ik.value),
        ),
    ]


def setting_comparisons(summary: pd.DataFrame) -> list[Comparison]:
    """Success rate and grasp time of every summary row on the paper's geometry against the paper's, one pair of
    rows per setting (settings are not pooled: they may differ in robot, observer or compute)."""
    rows = paper_rows(summary)
    success, grasp = PAPER["success"], PAPER["grasp_time"]
    k_paper, n_paper = PAPER_TRIALS
    if rows.empty:
        none = "no run on the paper's geometry"
        return [
            Comparison("success", "", f"{k_paper}/{n_paper} = {success.value:.2f}", none, NO_VERDICT),
            Comparison("grasp time (s)", "", f"{grasp.value:.1f}", none, NO_VERDICT),
        ]
    out = []
    for _, row in rows.iterrows():
        n, k = int(row["trials"]), int(row["successes"])
        mean = float(row.get("grasp_time_mean", math.nan))
        out += [
            Comparison(
                "success",
                str(row["setting"]),
                f"{k_paper}/{n_paper} = {success.value:.2f}",
                row_rate(row),
                rate_verdict(k, n, success.value, interval(row)),
            ),
            Comparison(
                "grasp time (s)",
                str(row["setting"]),
                f"{grasp.value:.1f}",
                mean_std(mean, row.get("grasp_time_std")),
                time_verdict(mean, grasp.value),
            ),
        ]
    return out


def paper_sweeps(sources: Sequence[Source]) -> list[Source]:
    """The sources whose t_pose sweep has the paper's sweep geometry."""
    return [s for s in sources if s.tpose is not None and sweep_geometry(s)[0] == GEOMETRY_PAPER]


def comparisons(sources: Sequence[Source]) -> list[Comparison]:
    """The paper table's rows: per t_pose sweep on the paper's sweep geometry, then per setting on its geometry."""
    rows = []
    for s in paper_sweeps(sources):
        rows += tpose_comparisons(s.tpose, s.display)
    summary = combine(sources, "summary")
    if summary is not None:
        rows += setting_comparisons(summary)
    return rows


def power_note(summary: pd.DataFrame | None) -> str:
    """What the trial counts can tell: for each distinct count on the paper's geometry whose interval contains
    the paper's rate, a plain sentence; and how many straight successes would exclude the paper's rate."""
    rate = PAPER["success"].value
    k_paper, n_paper = PAPER_TRIALS
    low_p, high_p = wilson_interval(k_paper, n_paper)
    lines = [f"The paper's own {k_paper}/{n_paper} has the Wilson 95 % interval [{low_p:.2f}, {high_p:.2f}]."]
    rows = paper_rows(summary) if summary is not None else pd.DataFrame()
    seen = set()
    for _, row in rows.iterrows():
        k, n = int(row["successes"]), int(row["trials"])
        low, high = interval(row)
        if (k, n) in seen or not low <= rate <= high:
            continue
        seen.add((k, n))
        lines.append(
            f"dgrasp's {k}/{n} has [{low:.2f}, {high:.2f}], which contains the paper's {rate:g}: "
            f"{n} trials cannot tell {_pct(rate)} from {_pct(k / n)}."
        )
    needed = trials_to_exceed(rate)
    lines.append(
        f"With no failure at all, the interval's lower end passes {rate:g} only from {needed} trials on, so only a "
        f"run of {needed} or more could show dgrasp ahead of the paper's success rate."
    )
    return " ".join(lines)
