"""results/README.md from the run folders alone (CSVs, spec.yaml, run.json): dgrasp beside the paper like for
like, dgrasp's own settings, the compute-cost study, the failure reasons and the figures. `dgrasp report` and
`make reproduce` both call `build_readme`.

The output depends only on the inputs (no timestamps, no absolute paths), so a rerun gives the same file; it
never depends on rendering (figures are named from the data and linked when their PNG exists).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from dgrasp.failures import markdown_list
from dgrasp.files import atomic_write_text
from dgrasp.report import plots
from dgrasp.report.catalog import (
    COMPUTE_KEY,
    GEOMETRY_OWN,
    GEOMETRY_PAPER,
    GEOMETRY_TEXT,
    PAPER,
    SWEEP_TEXT,
    NoResultsError,
    Source,
    combine,
    compute_cost_table,
    find_sources,
    is_compute_cost,
    labelled,
    paper_rows,
    sweep_geometry,
    trials_to_exceed,
    wilson_interval,
)
from dgrasp.report.catalog.object_rows import objects_section
from dgrasp.report.compare import (
    BEHIND,
    TOLERANCE,
    Comparison,
    comparisons,
    power_note,
    rate_verdict,
    setting_comparisons,
    time_verdict,
    tpose_comparisons,
)
from dgrasp.report.markdown import NO_DATA, markdown_table, mean_std, reference_text, row_rate, settings_table, text

__all__ = [
    "Comparison",
    "NoResultsError",
    "build_readme",
    "comparisons",
    "figure_section",
    "rate_verdict",
    "readme_text",
    "setting_comparisons",
    "time_verdict",
    "tpose_comparisons",
    "write_results_readme",
]

NO_EVALUATIONS = "No evaluations (summary.csv) found."
MEDIA_STEMS = ("scene",)  # PNGs written by `make reproduce` (dgrasp render), not by `dgrasp plot`
NOT_LINKED = (
    "PNGs only: `dgrasp plot` writes a PDF beside each PNG, and `make reproduce` also writes an animated GIF of one "
    "trial per path type (`figures/trial_<path>.gif`) there; PDFs and GIFs are not committed, so they are not "
    "linked here."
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
    "compute_cost": "Compute cost — success rate and grasp time against the sim time charged per IK solve",
    "trial_topdown": "Top-down view of one trial",
}


# -- runs -----------------------------------------------------------------------------------------------------


def run_geometry(source: Source) -> str:
    """'the paper's', "dgrasp's own" or "the paper's in some settings" (a sweep: the paper's sweep or not)."""
    if source.summary is None:
        return "the paper's sweep" if sweep_geometry(source)[0] == GEOMETRY_PAPER else "dgrasp's own sweep"
    kinds = set(labelled(source, "summary")["geometry"])
    if kinds == {GEOMETRY_PAPER}:
        return "the paper's"
    return "dgrasp's own" if GEOMETRY_PAPER not in kinds else "the paper's in some settings"


def runs_table(sources: Sequence[Source]) -> str:
    """One row per run: the command, base spec, robot and options run.json records, and the geometry."""
    rows = []
    for s in sources:
        recorded = s.run.recorded
        unknown = "run.json corrupt" if "run.json" in s.damaged else "not recorded"
        sets = ", ".join(f"{k}={v}" for k, v in s.run.sets) or NO_DATA
        grids = " ".join(f"`{g}`" for g in s.run.grids) or NO_DATA  # one code span each: a paired grid has ';'s
        robot = (s.spec or {}).get("robot", "spec.yaml corrupt" if "spec.yaml" in s.damaged else NO_DATA)
        rows.append(
            (
                s.label,
                s.run.tier or NO_DATA,
                s.run.command or (unknown if "run.json" in s.damaged else NO_DATA),
                f"`{s.run.base_spec}`" if recorded else unknown,
                str(robot),
                sets if recorded else unknown,
                grids if recorded else unknown,
                run_geometry(s),
            )
        )
    return markdown_table(("run", "tier", "command", "base spec", "robot", "--set", "--grid", "geometry"), rows)


def runs_section(sources: Sequence[Source]) -> str:
    return "\n\n".join(
        [
            "## Runs",
            "Each run folder, the `reproduce` tier and the command that made it (run.json: `make reproduce` runs "
            "tier paper, `make reproduce-all` tiers paper and all, `make reproduce-full` tier full; — made by hand "
            "or before tiers were recorded) and its geometry (spec.yaml). A setting's label "
            "names its run and every spec key that differs from the run's base spec: its grid keys, then its --set "
            "options (path type and speed are named in words). `not recorded`: run.json names no spec file, so "
            "only the grid keys are known; `run.json corrupt`, `spec.yaml corrupt`: the file is there but cannot "
            "be read.",
            runs_table(sources),
        ]
    )


# -- dgrasp beside the paper ----------------------------------------------------------------------------------


def paper_table(rows: Sequence[Comparison]) -> str:
    cells = [(c.quantity, c.setting or NO_DATA, c.paper, c.measured, c.verdict) for c in rows]
    return markdown_table(("quantity", "setting", "paper", "dgrasp (measured)", "verdict"), cells)


def paper_section(sources: Sequence[Source], summary: pd.DataFrame | None) -> str:
    """The like-for-like comparison: verdicts, what the trial counts can tell, references, the settings."""
    references = "\n".join(f"- {ref.citation}: {reference_text(ref)}" for ref in PAPER.values())
    on_paper = paper_rows(summary) if summary is not None else None
    parts = [
        "## dgrasp beside the paper",
        "Like for like only. A setting is compared when its resolved spec (spec.yaml, with its grid values) has "
        f"the paper's geometry — {GEOMETRY_TEXT} — with either robot; a t_pose sweep when it has the paper's "
        f"sweep geometry ({SWEEP_TEXT}). Every other setting is dgrasp's own and is reported below without a "
        "verdict.",
        paper_table(comparisons(sources)),
        f"Verdicts: a time is *comparable* within ±{TOLERANCE * 100:g} % of the paper's, else *ahead* (shorter) or "
        "*behind* (longer); the offset compares |mean|. A success rate is *comparable* when the paper's rate lies "
        "inside dgrasp's Wilson 95 % interval, *ahead* or *behind* when the whole interval is above or below it. "
        "The paper states no maximum offset.",
        f"**What the trial counts can tell.** {power_note(summary)}",
        f"References:\n\n{references}",
    ]
    if on_paper is not None and not on_paper.empty:
        parts += ["### Settings on the paper's geometry", settings_table(on_paper)]
    return "\n\n".join(parts)


def behind_section(rows: Sequence[Comparison]) -> str:
    """Every comparison whose verdict is 'behind', so the README says where dgrasp is behind as plainly."""
    behind = [c for c in rows if c.verdict == BEHIND]
    if not behind:
        body = "On the paper's geometry, no quantity is behind the paper's."
    else:
        lines = [f"- {c.quantity}, {c.setting or 'no setting'}: {c.measured} (paper: {c.paper})" for c in behind]
        body = "On the paper's geometry:\n\n" + "\n".join(lines)
    return f"## Where dgrasp is behind the paper\n\n{body}"


# -- dgrasp's own ---------------------------------------------------------------------------------------------


def differences_table(own: pd.DataFrame) -> str:
    """Per run, every way its settings differ from the paper's layout (the speed is in each label)."""
    rows = []
    for source, frame in own.groupby("source", sort=False):
        items = [i for text_ in frame["differences"] for i in text_.split("; ") if not i.startswith("path.speed=")]
        rows.append((source, "; ".join(dict.fromkeys(items)) or "only the speed"))
    return markdown_table(("run", "differs from the paper's geometry in"), rows)


def own_sweeps_table(sources: Sequence[Source]) -> str | None:
    """The t_pose sweeps not on the paper's sweep geometry, with their numbers and no verdict."""
    rows = []
    for s in sources:
        kind, diff = sweep_geometry(s)
        if s.tpose is None or kind == GEOMETRY_PAPER:
            continue
        rows += [(c.quantity, s.display, c.measured, diff) for c in tpose_comparisons(s.tpose, s.display)]
    if not rows:
        return None
    return markdown_table(("quantity", "sweep", "dgrasp (measured)", "differs from the paper's sweep in"), rows)


def failure_list(summary: pd.DataFrame) -> str:
    """'- setting: k/n = r [low, high]; reasons' for every setting with a failed trial."""
    failed = summary[summary["successes"].astype(int) < summary["trials"].astype(int)]
    if failed.empty:
        return "No setting of dgrasp's own had a failed trial."
    lines = [
        f"- {r['setting']}: {row_rate(r)}; {text(r.get('failures'), 'no reason recorded')}"
        for _, r in failed.iterrows()
    ]
    return "Settings of dgrasp's own with failed trials:\n\n" + "\n".join(lines)


def own_section(sources: Sequence[Source], summary: pd.DataFrame | None) -> str:
    """dgrasp's own settings (every setting not on the paper's geometry, compute-cost studies aside)."""
    parts = ["## dgrasp's own settings"]
    sweeps = own_sweeps_table(sources)
    own = None
    if summary is not None:
        studies = {s.display for s in sources if is_compute_cost(s)}
        own = summary[(summary["geometry"] == GEOMETRY_OWN) & ~summary["source"].isin(studies)]
    if (own is None or own.empty) and sweeps is None:
        return "\n\n".join([*parts, "Every run is on the paper's geometry."])
    parts.append(
        "These differ from the paper's geometry, so they are dgrasp's own: reported with their trial counts and "
        "Wilson 95 % intervals, never with a verdict against the paper. Compute-cost studies have their own section."
    )
    if own is not None and not own.empty:
        parts += [differences_table(own), settings_table(own), failure_list(own)]
    if sweeps is not None:
        parts += ["t_pose sweeps not on the paper's sweep geometry:", sweeps]
    return "\n\n".join(parts)


def compute_cost_section(sources: Sequence[Source]) -> str | None:
    """The compute-cost table (runs whose grid varies planner.ik_call_s), or None when there is none."""
    table = compute_cost_table(sources)
    if table is None:
        return None
    rows = [
        (
            r["series"],
            f"{r['ik_call_s']:g}",
            str(int(r["trials"])),
            row_rate(r),
            mean_std(r.get("grasp_time_mean"), r.get("grasp_time_std")),
            text(r.get("failures"), "none"),
        )
        for _, r in table.iterrows()
    ]
    header = ("series", "IK cost per solve (s)", "trials", "success [95 % CI]", "grasp time (s)", "failures")
    ik = PAPER["ik_time"]
    intro = (
        f"Runs whose grid varies `{COMPUTE_KEY}`, the sim time charged per IK solve (planner.compute_time: model); "
        f"the paper's IK solves took {ik.value:g} s on average ({ik.citation}). One series per run, speed and "
        "other grid keys; settings on the paper's geometry are also in the paper table above."
    )
    return "\n\n".join(["## Compute cost", intro, markdown_table(header, rows)])


POWERED_TRIALS = 100  # a setting with at least this many trials is a headline result (`make reproduce-full`)


def powered_section(summary: pd.DataFrame | None) -> str | None:
    """Every setting run with at least POWERED_TRIALS trials, on any geometry, with its Wilson 95 % interval."""
    rows = None if summary is None else summary[summary["trials"] >= POWERED_TRIALS]
    if rows is None or rows.empty:
        return None
    n = int(rows["trials"].min())
    intro = (
        f"The settings run with at least {POWERED_TRIALS} trials: `make reproduce-full`, the headline settings for "
        f"every controller. With {n} trials a perfect record has a Wilson 95 % lower bound of "
        f"{wilson_interval(n, n)[0]:.3f}; to claim a success rate of at least 99 %, {trials_to_exceed(0.99)} trials "
        "out of as many must succeed. Those on the paper's geometry are also in the paper table above."
    )
    return "\n\n".join(["## Powered headline settings", intro, settings_table(rows)])


def failure_section() -> str:
    return (
        "## Failure reasons\n\n"
        "`failure_reason` in trials.csv (empty on success) is one of these values (`dgrasp/failures.py`); the "
        "*failures* columns above count trials per reason, and a reason not listed here is shown as recorded.\n\n"
        + markdown_list().rstrip("\n")
    )


# -- figures --------------------------------------------------------------------------------------------------


def figure_section(figures_dir: Path, readme_dir: Path, stems: Sequence[str] | None = None) -> str:
    """Each PNG of `stems` (plus the media PNGs) that exists in `figures_dir`, in FIGURE_CAPTIONS order, linked
    relative to the README; `stems` None: every PNG there. PDFs and GIFs are never linked (not committed)."""
    figures_dir = Path(figures_dir)
    if stems is None:
        wanted = sorted(p.stem for p in figures_dir.glob("*.png")) if figures_dir.is_dir() else []
    else:
        wanted = [*MEDIA_STEMS, *stems]
    pngs = sorted((figures_dir / f"{s}.png" for s in dict.fromkeys(wanted)), key=_figure_order)
    parts = [NOT_LINKED]
    for png in (p for p in pngs if p.is_file()):
        caption = _caption(png.stem)
        parts.append(f"### {caption}\n\n![{caption}]({_relative(png, readme_dir)})")
    return "\n\n".join(parts) if len(parts) > 1 else "No figures yet: run `dgrasp plot`."


def _prefix(stem: str) -> str:
    return next((p for p in FIGURE_CAPTIONS if stem == p or stem.startswith(p + "_")), "")


def _figure_order(path: Path) -> tuple[int, str]:
    prefix = _prefix(path.stem)
    return (list(FIGURE_CAPTIONS).index(prefix) if prefix else len(FIGURE_CAPTIONS), path.stem)


def _caption(stem: str) -> str:
    prefix = _prefix(stem)
    if not prefix:
        return stem
    rest = stem[len(prefix) :].lstrip("_")
    return f"{FIGURE_CAPTIONS[prefix]} ({rest})" if rest else FIGURE_CAPTIONS[prefix]


def _relative(path: Path, start: Path) -> str:
    return Path(os.path.relpath(path, start)).as_posix()


# -- the whole README -----------------------------------------------------------------------------------------


def readme_text(sources: Sequence[Source], figures_dir: Path, readme_dir: Path, extra: str | None = None) -> str:
    """The whole results README as markdown."""
    runs = ", ".join(f"`{s.label}`" for s in sources) or "none"
    summary = combine(sources, "summary")
    compared = comparisons(sources)
    parts = [
        "# dgrasp results",
        "Generated by `dgrasp report` (`dgrasp/report.py`) from the run folders' CSVs, spec.yaml and run.json "
        "alone; regenerate it rather than edit it.\n"
        f"Run folders: {runs}.",
        *([extra.strip()] if extra and extra.strip() else []),
        runs_section(sources),
        paper_section(sources, summary),
        behind_section(compared),
        *filter(None, [powered_section(summary)]),
        own_section(sources, summary) if summary is not None or sources else NO_EVALUATIONS,
        *filter(None, [compute_cost_section(sources), objects_section(sources, _picture(figures_dir, readme_dir))]),
        failure_section(),
        "## Figures",
        figure_section(figures_dir, readme_dir, plots.figure_stems(sources)),
    ]
    return "\n\n".join(parts) + "\n"


def _picture(figures_dir: Path, readme_dir: Path) -> str | None:
    png = figures_dir / "objects.png"
    return _relative(png, readme_dir) if png.exists() else None


def write_results_readme(
    sources: Sequence[Source], figures_dir: str | Path, out_path: str | Path, extra: str | None = None
) -> Path:
    """Write the results README (markdown) to `out_path` atomically; `extra` is markdown placed after the intro.

    Returns `out_path`.
    """
    out_path = Path(out_path)
    atomic_write_text(out_path, readme_text(sources, Path(figures_dir), out_path.parent, extra))
    return out_path


def build_readme(run_dirs: Sequence[str | Path], out_path: str | Path, figures_dir: str | Path | None = None) -> Path:
    """`dgrasp report`: find the run folders under `run_dirs` and write the README to `out_path`; figures are
    linked from `figures_dir` (default: figures/ beside the README). Raises NoResultsError for an empty folder."""
    out_path = Path(out_path)
    sources = find_sources(run_dirs)
    return write_results_readme(sources, figures_dir or out_path.parent / "figures", out_path)
