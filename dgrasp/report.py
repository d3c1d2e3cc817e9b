"""results/README.md: every setting's numbers, dgrasp beside the paper's, and the figures, from the CSVs alone.

The output depends only on the inputs (no timestamps, no absolute paths), so a rerun gives the same file.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from dgrasp.evaluate import wilson_interval
from dgrasp.plots import PAPER, PAPER_PATH, PAPER_SPEED, Source, combine, paper_setting
from dgrasp.results import atomic_write_text

TOLERANCE = 0.10  # a time within ±10 % of the paper's is "comparable"
NO_DATA = "—"
NOT_COMMITTED = (
    "The PDFs and the animated GIFs are written by `make reproduce` next to the PNGs but are not committed (git "
    "keeps the small PNGs and CSVs); run it to see them."
)
FIGURE_CAPTIONS = {  # file-name prefix -> caption, in the order the figures appear
    "scene": "The setup — robot, carrier, cube and the perception (side) camera, and what that camera sees",
    "fig4_tpose": "Fig. 4 — t_pose estimate and actual against iteration",
    "fig5_offset": "Fig. 5 — t_pose offset (actual − estimate) against iteration",
    "fig6_ik_time": "Fig. 6 — IK solution time per point, charged (sim) and measured (wall)",
    "fig7_grasp_time": "Fig. 7 — grasp time per trial",
    "success_vs_speed": "Success rate against speed, with Wilson 95 % intervals",
    "pred_error_vs_horizon": "Prediction error against horizon",
    "failure_reasons": "Failure reasons per setting",
    "trial_topdown": "Top-down view of one trial",
}
ANIMATION_CAPTION = "One trial, animated"  # trial_<path>.gif from `dgrasp render` (make reproduce writes them)
ANIMATION_ORDER = ("linear", "circular", "sinusoidal")
ANIMATION_LEGEND = (
    "Cyan: the true path; yellow, dashed: the path predicted at the decision; magenta: the chosen intercept."
)


@dataclass(frozen=True)
class Comparison:
    """One row of the paper table: the quantity, the paper's value, dgrasp's, and the verdict (all text)."""

    quantity: str
    paper: str
    measured: str
    verdict: str


# -- verdicts -------------------------------------------------------------------------------------------------


def time_verdict(measured: float, paper: float, tolerance: float = TOLERANCE) -> str:
    """'comparable' within ±tolerance (relative) of `paper`, else 'ahead' (shorter) or 'behind' (longer)."""
    if not math.isfinite(measured):
        return "no data"
    if abs(measured - paper) <= tolerance * abs(paper):
        return "comparable"
    return "ahead" if measured < paper else "behind"


def rate_verdict(successes: int, trials: int, paper: float) -> str:
    """'comparable' when `paper` lies inside the Wilson 95 % interval of successes/trials, else ahead/behind."""
    if trials == 0:
        return "no data"
    low, high = wilson_interval(successes, trials)
    if low <= paper <= high:
        return "comparable"
    return "ahead" if low > paper else "behind"


# -- the comparison with the paper ----------------------------------------------------------------------------


def tpose_comparisons(tpose: pd.DataFrame, label: str = "") -> list[Comparison]:
    """t_pose mean, offset mean/max and IK time of one sweep against the paper's."""
    where = f" — {label}" if label else ""
    actual = tpose["t_pose_actual"].dropna()
    offset = tpose["offset"].dropna()
    wall, sim = tpose["ik_time_wall"].dropna(), tpose["ik_time_sim"].dropna()
    t_pose, off, ik = PAPER["t_pose_mean"], PAPER["offset_mean"], PAPER["ik_time"]
    offset_max = offset.abs().max() if len(offset) else math.nan
    return [
        Comparison(
            f"t_pose mean (s){where}",
            f"{t_pose.value:.2f}",
            f"{_num(actual.mean(), 2)} ({len(actual)} of {len(tpose)} points reachable)",
            time_verdict(_mean(actual), t_pose.value),
        ),
        Comparison(
            f"t_pose offset, actual − estimate: mean / max (s){where}",
            f"{off.value:.3f} / {NO_DATA}",
            f"{_num(offset.mean(), 3)} / {_num(offset_max, 3)}",
            time_verdict(abs(_mean(offset)), off.value),
        ),
        Comparison(
            f"IK time per point (s){where}",
            f"{ik.value:.3f}",
            f"{_num(wall.mean(), 3)} measured (wall); {_num(sim.mean(), 3)} charged (sim)",
            time_verdict(_mean(wall), ik.value),
        ),
    ]


def setting_comparisons(summary: pd.DataFrame) -> list[Comparison]:
    """Success rate and grasp time of every setting at the paper's (linear, 0.1 m/s) against the paper's, one
    pair of rows per setting (settings are not pooled: they may differ in robot or geometry)."""
    rows = paper_setting(summary)
    success, grasp = PAPER["success"], PAPER["grasp_time"]
    setting = f"{PAPER_PATH}, {PAPER_SPEED:g} m/s"
    if rows.empty:
        return [
            Comparison(f"success at {setting}", f"24/25 = {success.value:.2f}", f"no run at {setting}", "no data"),
            Comparison(f"grasp time at {setting} (s)", f"{grasp.value:.1f}", f"no run at {setting}", "no data"),
        ]
    out = []
    for _, row in rows.iterrows():
        where = row["setting"] if "setting" in row else setting
        source = f"{row['source']}: " if "source" in row and str(row["source"]) not in str(where) else ""
        n, k = int(row["trials"]), int(row["successes"])
        mean, std = float(row["grasp_time_mean"]), float(row["grasp_time_std"])
        out += [
            Comparison(
                f"success — {source}{where}",
                f"24/25 = {success.value:.2f}",
                _rate_text(k, n),
                rate_verdict(k, n, success.value),
            ),
            Comparison(
                f"grasp time (s) — {source}{where}",
                f"{grasp.value:.1f}",
                _mean_std(mean, std),
                time_verdict(mean, grasp.value),
            ),
        ]
    return out


def comparisons(sources: Sequence[Source]) -> list[Comparison]:
    """The paper table's rows: per t_pose sweep (labelled when there are several), then the paper's setting."""
    tposes = [s for s in sources if s.tpose is not None]
    rows = []
    for s in tposes:
        rows += tpose_comparisons(s.tpose, s.display if len(tposes) > 1 else "")
    summary = combine(sources, "summary")
    if summary is not None:
        rows += setting_comparisons(summary)
    return rows


# -- markdown -------------------------------------------------------------------------------------------------


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub markdown table; '|' inside cells is escaped."""

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(str(c).replace("|", r"\|") for c in cells) + " |"

    return "\n".join([line(header), line(["---"] * len(header)), *(line(r) for r in rows)])


def paper_table(sources: Sequence[Source]) -> str:
    rows = [(c.quantity, c.paper, c.measured, c.verdict) for c in comparisons(sources)]
    return markdown_table(("quantity", "paper", "dgrasp (measured)", "verdict"), rows)


def settings_table(summary: pd.DataFrame) -> str:
    """One row per summary row: run, setting, trials, success (95 % CI), grasp time, prediction error, failures."""
    rows = []
    for _, r in summary.iterrows():
        rows.append(
            (
                r["source"],
                r["setting"],
                str(int(r["trials"])),
                _rate_text(int(r["successes"]), int(r["trials"])),
                _mean_std(r.get("grasp_time_mean", math.nan), r.get("grasp_time_std", math.nan)),
                _num(r.get("pred_error_mean", math.nan) * 1000, 1),
                _text(r.get("failures"), "none"),
            )
        )
    header = ("run", "setting", "trials", "success [95 % CI]", "grasp time (s)", "pred. error (mm)", "failures")
    return markdown_table(header, rows)


def figure_section(figures_dir: Path, readme_dir: Path) -> str:
    """Each PNG in `figures_dir`, in FIGURE_CAPTIONS order, embedded with a path relative to the README (and
    a link to its PDF when there is one), then each animated GIF (trial_<path>.gif) by name."""
    pngs = sorted(Path(figures_dir).glob("*.png"), key=_figure_order) if Path(figures_dir).is_dir() else []
    gifs = sorted(Path(figures_dir).glob("*.gif"), key=_animation_order) if Path(figures_dir).is_dir() else []
    if not pngs and not gifs:
        return "No figures yet."
    parts = []
    for png in pngs:
        caption = _caption(png.stem)
        link = _relative(png, readme_dir)
        pdf = png.with_suffix(".pdf")
        pdf_link = f" ([PDF]({_relative(pdf, readme_dir)}))" if pdf.is_file() else ""
        parts.append(f"### {caption}\n\n![{caption}]({link}){pdf_link}")
    for gif in gifs:
        rest = gif.stem.removeprefix("trial_").replace("_", " ")
        caption = f"{ANIMATION_CAPTION} ({rest})"
        parts.append(f"### {caption}\n\n![{caption}]({_relative(gif, readme_dir)})\n\n{ANIMATION_LEGEND}")
    if gifs or any(png.with_suffix(".pdf").is_file() for png in pngs):
        parts.insert(0, NOT_COMMITTED)
    return "\n\n".join(parts)


def shortfalls(summary: pd.DataFrame) -> str:
    """The settings whose success rate is below the paper's 24/25 beyond doubt (the Wilson interval's top is lower),
    with their failure reasons; computed, so the README says where dgrasp is behind as plainly as where it is ahead."""
    paper = PAPER["success"].value
    behind = summary[summary["success_high95"].astype(float) < paper]
    if behind.empty:
        return f"No setting's success rate is below the paper's {paper:g} beyond its 95 % interval."
    lines = [
        f"- {row['setting']}: {_rate_text(int(row['successes']), int(row['trials']))}; "
        f"{_text(row.get('failures'), 'no failures recorded')}"
        for _, row in behind.iterrows()
    ]
    return f"Success below the paper's {paper:g} beyond the 95 % interval:\n\n" + "\n".join(lines)


def readme_text(sources: Sequence[Source], figures_dir: Path, readme_dir: Path, extra: str | None = None) -> str:
    """The whole results README as markdown."""
    runs = ", ".join(f"`{s.label}`" for s in sources) or "none"
    summary = combine(sources, "summary")
    references = "\n".join(f"- {ref.citation}: {_ref_text(ref)}" for ref in PAPER.values())
    parts = [
        "# dgrasp results",
        "Generated by `dgrasp/report.py` from the run folders' CSVs; regenerate it rather than edit it.\n"
        f"Run folders: {runs}.",
        *([extra.strip()] if extra and extra.strip() else []),
        "## dgrasp beside the paper",
        paper_table(sources),
        f"Verdicts: a time is *comparable* within ±{TOLERANCE * 100:g} % of the paper's, else *ahead* (shorter) or "
        "*behind* (longer); the offset compares |mean|. A success rate is *comparable* when the paper's rate lies "
        "inside dgrasp's Wilson 95 % interval. The paper states no maximum offset.",
        f"References:\n\n{references}",
        "## Where dgrasp is behind the paper",
        shortfalls(summary) if summary is not None else "No evaluations (summary.csv) found.",
        "## Every setting",
        settings_table(summary) if summary is not None else "No evaluations (summary.csv) found.",
        "## Figures",
        figure_section(figures_dir, readme_dir),
    ]
    return "\n\n".join(parts) + "\n"


def write_results_readme(
    sources: Sequence[Source], figures_dir: str | Path, out_path: str | Path, extra: str | None = None
) -> Path:
    """Write the results README (markdown) to `out_path` atomically; `extra` is markdown placed after the intro.

    Returns `out_path`.
    """
    out_path = Path(out_path)
    atomic_write_text(out_path, readme_text(sources, Path(figures_dir), out_path.parent, extra))
    return out_path


# -- formatting -----------------------------------------------------------------------------------------------


def _mean(values: pd.Series) -> float:
    return float(values.mean()) if len(values) else math.nan


def _num(value: float, digits: int) -> str:
    return f"{value:.{digits}f}" if value is not None and math.isfinite(value) else NO_DATA


def _text(value, empty: str) -> str:
    """`value` as text, or `empty` for NaN, None and ''."""
    return value if isinstance(value, str) and value.strip() else empty


def _rate_text(successes: int, trials: int) -> str:
    """'24/25 = 0.96 [0.80, 0.99]'."""
    if trials == 0:
        return NO_DATA
    low, high = wilson_interval(successes, trials)
    return f"{successes}/{trials} = {successes / trials:.2f} [{low:.2f}, {high:.2f}]"


def _mean_std(mean: float, std: float) -> str:
    if not math.isfinite(mean):
        return NO_DATA
    return f"{mean:.2f} ± {std:.2f}" if math.isfinite(std) else f"{mean:.2f}"


def _ref_text(ref) -> str:
    span = f"{ref.low:g}–{ref.high:g}" if ref.low is not None else f"{ref.value:g}"
    unit = f" {ref.unit}" if ref.unit else ""
    at = f" at {ref.speed:g} m/s" if ref.speed is not None else ""
    return f"{span}{unit}{at}"


def _prefix(stem: str) -> str:
    return next((p for p in FIGURE_CAPTIONS if stem == p or stem.startswith(p + "_")), "")


def _figure_order(path: Path) -> tuple[int, str]:
    prefix = _prefix(path.stem)
    return (list(FIGURE_CAPTIONS).index(prefix) if prefix else len(FIGURE_CAPTIONS), path.stem)


def _animation_order(path: Path) -> tuple[int, str]:
    rest = path.stem.removeprefix("trial_")
    return (ANIMATION_ORDER.index(rest) if rest in ANIMATION_ORDER else len(ANIMATION_ORDER), path.stem)


def _caption(stem: str) -> str:
    prefix = _prefix(stem)
    if not prefix:
        return stem
    rest = stem[len(prefix) :].lstrip("_")
    return f"{FIGURE_CAPTIONS[prefix]} ({rest})" if rest else FIGURE_CAPTIONS[prefix]


def _relative(path: Path, start: Path) -> str:
    return Path(os.path.relpath(path, start)).as_posix()
