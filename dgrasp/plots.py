"""Figures from run folders' CSVs alone: the paper's Fig. 4–7 and ours, as PNG (150 dpi) and PDF.

Every `plot_*` function takes DataFrames and returns a matplotlib Figure; nothing is saved there. Figures are
built with `matplotlib.figure.Figure` (no pyplot, so no global figure registry and no GUI backend). `save_figure`
writes byte-stable files (fixed metadata) through atomic writes, and `plot_all` draws what the sources allow.
"""

from __future__ import annotations

import io
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from types import MappingProxyType

import matplotlib
import numpy as np
import pandas as pd
import yaml
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from dgrasp.results import atomic_write_bytes

DPI = 150
MAX_SERIES = 6  # at most this many settings in one line plot; more are dropped (Fig. 7) or pooled per path
PAPER_SPEED = 0.1  # the paper's belt speed (m/s)
PAPER_PATH = "linear"
HORIZON_COLUMN = re.compile(r"^pred_err_h(\d{3})$")  # pred_err_h025 -> 0.25 s ahead
FAILURE_REASONS = (
    "no_feasible_intercept",
    "missed",
    "dropped",
    "collision",
    "diverged",
    "timeout",
    "crash",
    "error",
    "unreachable_lift",
)
PNG_METADATA = {"Software": None}
PDF_METADATA = {"Creator": None, "Producer": None, "CreationDate": None}


@dataclass(frozen=True)
class Reference:
    """A published number to compare against: `value` in `unit`, optionally a range (low, high), at `speed` (m/s)."""

    value: float
    unit: str
    who: str
    where: str
    low: float | None = None
    high: float | None = None
    speed: float | None = None

    @property
    def citation(self) -> str:
        return f"{self.who}, {self.where}"


PAPER = MappingProxyType(  # the published numbers dgrasp is compared with, in one place
    {
        "t_pose_mean": Reference(2.92, "s", "Dosi et al.", "Fig. 4 (text and published raw CSV)"),
        "offset_mean": Reference(0.118, "s", "Dosi et al.", "Fig. 5 (text and published raw CSV)"),
        "ik_time": Reference(0.094, "s", "Dosi et al.", "Fig. 6"),
        "grasp_time": Reference(7.2, "s", "Dosi et al.", "Fig. 7", speed=PAPER_SPEED),
        "success": Reference(0.96, "", "Dosi et al.", "results text (24/25 trials)", speed=PAPER_SPEED),
        "peer_success": Reference(0.90, "", "Akinola et al.", "IROS 2021", low=0.87, high=0.93, speed=0.05),
        "peer_grasp_time": Reference(8.3, "s", "Akinola et al.", "IROS 2021", speed=0.05),
    }
)

REQUIRED = {
    "tpose": ("iteration", "y", "t_pose_estimate", "t_pose_actual", "offset", "ik_time_wall", "ik_time_sim"),
    "trials": ("point", "trial", "path", "speed", "success", "failure_reason", "grasp_time"),
    "summary": ("path", "speed", "trials", "successes", "success_rate", "success_low95", "success_high95"),
    "examples": ("point", "trial", "kind", "x", "y", "feasible"),
}
BOOLEAN_COLUMNS = {"tpose": ("reachable",), "trials": ("success",), "examples": ("feasible",)}


class NoResultsError(Exception):
    """A folder given to `plot` is missing or holds no results."""


# -- sources --------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Source:
    """One run folder's tables (None where the CSV is absent), labelled by its path relative to the given root."""

    folder: Path
    label: str
    name: str | None = None
    tpose: pd.DataFrame | None = None
    trials: pd.DataFrame | None = None
    summary: pd.DataFrame | None = None
    examples: pd.DataFrame | None = None

    @property
    def display(self) -> str:
        """The label for legends and tables: the spec name too when the path does not already say it."""
        return f"{self.name} ({self.label})" if self.name and self.name not in self.label.split("/") else self.label

    @property
    def slug(self) -> str:
        """The label as a file-name part."""
        return re.sub(r"[^A-Za-z0-9._-]+", "-", self.label.replace("/", "_")).strip("-") or "run"


def find_sources(run_dirs: Sequence[str | Path]) -> list[Source]:
    """Every folder under each of `run_dirs` (itself included) that holds a results CSV.

    Raises NoResultsError naming the folder when one does not exist or holds no results anywhere below it.
    """
    sources: list[Source] = []
    seen: set[Path] = set()
    for root in map(Path, run_dirs):
        if not root.is_dir():
            raise NoResultsError(f"{root}: no such folder")
        found = _sources_under(root, prefix_root=len(run_dirs) > 1)
        if not found:
            names = ", ".join(f"{kind}.csv" for kind in REQUIRED)
            raise NoResultsError(f"{root}: no results in it or its subfolders (looked for {names})")
        sources += [s for s in found if s.folder.resolve() not in seen]
        seen.update(s.folder.resolve() for s in found)
    return _unique_labels(sources)


def _sources_under(root: Path, prefix_root: bool) -> list[Source]:
    folders = sorted({p.parent for kind in REQUIRED for p in root.rglob(f"{kind}.csv")})
    out = []
    for folder in folders:
        tables = {kind: read_table(folder / f"{kind}.csv", kind) for kind in REQUIRED}
        if all(t is None for t in tables.values()):
            continue
        rel = folder.relative_to(root).parts
        root_name = root.resolve().name or "run"
        parts = (root_name, *rel) if prefix_root or not rel else rel
        out.append(Source(folder, "/".join(parts), spec_name(folder), **tables))
    return out


def _unique_labels(sources: list[Source]) -> list[Source]:
    """Suffix -2, -3, … to labels that repeat (two roots of the same name)."""
    counts: dict[str, int] = {}
    out = []
    for s in sources:
        counts[s.label] = counts.get(s.label, 0) + 1
        n = counts[s.label]
        out.append(s if n == 1 else replace(s, label=f"{s.label}-{n}"))
    return out


def spec_name(folder: Path) -> str | None:
    """The `name:` of folder/spec.yaml, or None."""
    try:
        data = yaml.safe_load((folder / "spec.yaml").read_text())
    except (OSError, yaml.YAMLError):
        return None
    name = data.get("name") if isinstance(data, dict) else None
    return str(name) if name else None


def read_table(path: Path, kind: str) -> pd.DataFrame | None:
    """A results CSV with its boolean columns as bool, or None when the file is absent or empty."""
    if not path.is_file():
        return None
    try:
        frame = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return None
    if frame.empty:
        return None
    missing = [c for c in REQUIRED[kind] if c not in frame.columns]
    if missing:
        raise NoResultsError(f"{path}: not a {kind}.csv (missing columns: {', '.join(missing)})")
    for column in BOOLEAN_COLUMNS.get(kind, ()):
        if column in frame.columns:
            frame[column] = as_bool(frame[column])
    return frame


def as_bool(values: pd.Series) -> pd.Series:
    """True for True/'True'/'true'/1; False for everything else (including NaN and '')."""
    return values.map(lambda v: str(v).strip().lower() in ("true", "1", "1.0")).astype(bool)


# -- settings and series --------------------------------------------------------------------------------------


def grid_keys(frame: pd.DataFrame) -> list[str]:
    """The grid-key columns: between `point` and `trial` (trials.csv) or before `path` (summary.csv)."""
    columns = list(frame.columns)
    if "trial" in columns and "point" in columns:
        return columns[columns.index("point") + 1 : columns.index("trial")]
    return columns[: columns.index("path")] if "path" in columns else []


def setting_labels(frame: pd.DataFrame, with_speed: bool = True) -> pd.Series:
    """'linear 0.1 m/s' (+ ', key=value' for grid keys other than the path's type and speed), one per row."""
    extra = [k for k in grid_keys(frame) if k not in ("path.type", "path.speed", "point", "source")]

    def label(row) -> str:
        text = f"{row['path']} {row['speed']:g} m/s" if with_speed else str(row["path"])
        return ", ".join([text, *(f"{k}={row[k]}" for k in extra)])

    return frame.apply(label, axis=1).astype(str) if len(frame) else pd.Series([], dtype=str)


def combine(sources: Sequence[Source], kind: str) -> pd.DataFrame | None:
    """One table of `kind` over all sources, with columns source, point, setting and family (setting w/o speed).

    A setting or family label that occurs in more than one source is prefixed with the source's label.
    """
    frames = []
    for s in sources:
        frame = getattr(s, kind)
        if frame is None:
            continue
        point = frame["point"] if "point" in frame.columns else pd.Series(range(len(frame)), index=frame.index)
        frames.append(
            frame.assign(
                source=s.display, point=point, setting=setting_labels(frame), family=setting_labels(frame, False)
            )
        )
    if not frames:
        return None
    out = pd.concat(frames, ignore_index=True)
    for column in ("setting", "family"):
        shared = out.groupby(column)["source"].transform("nunique") > 1
        out.loc[shared, column] = out.loc[shared, "source"] + ": " + out.loc[shared, column]
    return out


def paper_setting(frame: pd.DataFrame) -> pd.DataFrame:
    """The rows at the paper's setting (a linear path at 0.1 m/s)."""
    return frame[(frame["path"] == PAPER_PATH) & np.isclose(frame["speed"].astype(float), PAPER_SPEED)]


def _with_settings(frame: pd.DataFrame) -> pd.DataFrame:
    """`frame` with setting/family columns (as `combine` adds them) when it comes straight from one CSV."""
    if "setting" in frame.columns:
        return frame
    return frame.assign(setting=setting_labels(frame), family=setting_labels(frame, False))


def _groups(frame: pd.DataFrame, by: str) -> list[tuple[str, pd.DataFrame]]:
    """(label, rows) per distinct value of `by`, in order of first appearance."""
    return [(str(key), rows) for key, rows in frame.groupby(by, sort=False)]


def horizon_columns(frame: pd.DataFrame) -> list[tuple[float, str]]:
    """(horizon in s, column) for the pred_err_h* columns, by horizon."""
    found = [(int(m.group(1)) / 100, c) for c in frame.columns if (m := HORIZON_COLUMN.match(c))]
    return sorted(found)


# -- drawing helpers ------------------------------------------------------------------------------------------


def _figure(width: float = 7.0, height: float = 4.2) -> tuple[Figure, Axes]:
    """A constrained-layout Figure (inches) with one Axes."""
    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    ax.grid(True, alpha=0.3)
    return fig, ax


def _title(text: str, label: str = "") -> str:
    return f"{text} [{label}]" if label else text


def reference_line(ax: Axes, key: str, what: str = "", style: str = "--", color: str = "black") -> None:
    """A horizontal line at PAPER[key] with gid 'paper:<key>' and a legend entry naming its source."""
    ref = PAPER[key]
    name = f"{ref.who} {what}".strip()
    label = f"{name}: {ref.value:g} {ref.unit}".strip()
    ax.axhline(ref.value, ls=style, lw=1.2, color=color, gid=f"paper:{key}", label=label)


def _mean_text(values: pd.Series, unit: str = "s") -> str:
    finite = values.dropna()
    return f"mean {finite.mean():.3f} {unit}" if len(finite) else "no data"


# -- the paper's figures (tpose.csv, trials.csv) --------------------------------------------------------------


def plot_tpose(tpose: pd.DataFrame, label: str = "") -> Figure:
    """Fig. 4: t_pose estimate and actual (s) against iteration, with the sweep's y (m) on a second axis."""
    fig, ax = _figure()
    it = tpose["iteration"]
    ax.plot(it, tpose["t_pose_estimate"], marker=".", label=f"estimate ({_mean_text(tpose['t_pose_estimate'])})")
    ax.plot(it, tpose["t_pose_actual"], marker=".", label=f"actual ({_mean_text(tpose['t_pose_actual'])})")
    reference_line(ax, "t_pose_mean", "mean")
    ax.set(xlabel="iteration", ylabel="t_pose (s)", title=_title("Fig. 4 — t_pose: estimate and actual", label))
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
    fig, ax = _figure()
    ax.plot(tpose["iteration"], tpose["offset"], marker=".", label=f"dgrasp ({_mean_text(tpose['offset'])})")
    reference_line(ax, "offset_mean", "mean")
    ax.set(
        xlabel="iteration",
        ylabel="offset: actual − estimate (s)",
        title=_title("Fig. 5 — t_pose offset", label),
    )
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(loc="best", fontsize="small")
    return fig


def plot_ik_time(tpose: pd.DataFrame, label: str = "") -> Figure:
    """Fig. 6: IK solution time per sweep point (s): charged by the compute model (sim) and measured (wall)."""
    fig, ax = _figure()
    it = tpose["iteration"]
    ax.plot(it, tpose["ik_time_sim"], marker=".", label=f"sim, charged ({_mean_text(tpose['ik_time_sim'])})")
    ax.plot(it, tpose["ik_time_wall"], marker=".", label=f"wall, measured ({_mean_text(tpose['ik_time_wall'])})")
    reference_line(ax, "ik_time")
    ax.set(xlabel="iteration", ylabel="IK time per point (s)", title=_title("Fig. 6 — IK solution time", label))
    ax.set_ylim(bottom=0)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(loc="best", fontsize="small")
    return fig


def plot_grasp_time(trials: pd.DataFrame, label: str = "") -> Figure:
    """Fig. 7: total grasp time (s) per trial, one series per setting; failed trials marked × at 0 s."""
    trials = _with_settings(trials)
    fig, ax = _figure()
    for setting, rows in _groups(trials, "setting"):
        ok = rows["success"].astype(bool)
        times = rows["grasp_time"].where(ok)
        text = f"{setting} ({_mean_text(times)}, {int(ok.sum())}/{len(rows)} grasped)"
        line = ax.plot(rows["trial"], times, marker="o", ms=4, label=text)[0]
        if (~ok).any():
            ax.scatter(rows.loc[~ok, "trial"], np.zeros(int((~ok).sum())), marker="x", color=line.get_color())
    reference_line(ax, "grasp_time")
    reference_line(ax, "peer_grasp_time", style=":", color="0.4")
    ax.set(xlabel="trial", ylabel="grasp time (s)", title=_title("Fig. 7 — grasp time per trial (× failed)", label))
    ax.set_ylim(bottom=0)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(loc="best", fontsize="small")
    return fig


# -- ours (summary.csv, trials.csv, examples.csv) -------------------------------------------------------------


def plot_success_vs_speed(summary: pd.DataFrame, label: str = "") -> Figure:
    """Success rate against object speed (m/s), one series per path type, with Wilson 95 % intervals."""
    summary = _with_settings(summary)
    speeds = summary.groupby("family")["speed"].transform("nunique")
    if (speeds > 1).any():  # speed sweeps only; single-speed settings (ablations) are in the README table
        summary = summary[speeds > 1]
    fig, ax = _figure(9.0, 4.6)
    markers = "osD^vP"
    for i, (family, rows) in enumerate(_groups(summary.sort_values("speed", kind="stable"), "family")):
        rate = rows["success_rate"].to_numpy(float)
        err = np.vstack([rate - rows["success_low95"].to_numpy(float), rows["success_high95"].to_numpy(float) - rate])
        ax.errorbar(rows["speed"], rate, yerr=err, marker=markers[i % len(markers)], capsize=3, label=family)
    paper, peer = PAPER["success"], PAPER["peer_success"]
    ax.plot(
        [paper.speed],
        [paper.value],
        marker="*",
        ms=14,
        ls="none",
        color="black",
        gid="paper:success",
        label=f"{paper.who}: {paper.value:g} at {paper.speed:g} m/s",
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
        title=_title("Success rate against speed (95 % Wilson intervals)", label),
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    return fig


def plot_pred_error_vs_horizon(trials: pd.DataFrame, by: str = "setting", label: str = "") -> Figure:
    """Prediction error (mm) against horizon (s): mean over trials per `by` group, band from 25 % to 75 %."""
    trials = _with_settings(trials)
    columns = horizon_columns(trials)
    horizons = [h for h, _ in columns]
    names = [c for _, c in columns]
    fig, ax = _figure(9.0, 4.4)
    for group, rows in _groups(trials, by):
        errors_mm = rows[names].astype(float) * 1000
        line = ax.plot(horizons, errors_mm.mean(), marker="o", label=f"{group} (n={len(rows)})")[0]
        lo, hi = errors_mm.quantile(0.25), errors_mm.quantile(0.75)
        ax.fill_between(horizons, lo.to_numpy(float), hi.to_numpy(float), color=line.get_color(), alpha=0.15)
    ax.set(
        xlabel="prediction horizon (s)",
        ylabel="prediction error (mm)",
        title=_title("Prediction error against horizon (mean; band 25–75 %)", label),
    )
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    return fig


def failure_counts(summary: pd.DataFrame) -> pd.DataFrame:
    """Failed trials per setting (rows) and reason (columns, known reasons first), from the `failures` text."""
    summary = _with_settings(summary)
    parsed = [_parse_failures(text) for text in summary.get("failures", pd.Series([""] * len(summary)))]
    counts = pd.DataFrame(parsed, index=summary["setting"].to_numpy()).fillna(0).astype(int)
    extra = sorted(c for c in counts.columns if c not in FAILURE_REASONS)
    return counts.reindex(columns=[r for r in FAILURE_REASONS if r in counts.columns] + extra)


def _parse_failures(text) -> dict[str, int]:
    """'missed: 1; dropped: 2' -> {'missed': 1, 'dropped': 2}."""
    if not isinstance(text, str):
        return {}
    pairs = (part.rpartition(":") for part in text.split(";") if part.strip())
    return {reason.strip(): int(float(n)) for reason, _, n in pairs if reason.strip()}


def plot_failure_reasons(summary: pd.DataFrame, label: str = "") -> Figure:
    """Failed trials per setting, stacked by reason (counts); each bar is labelled failures/trials."""
    summary = _with_settings(summary)
    counts = failure_counts(summary)
    fig, ax = _figure(width=max(7.0, 0.6 * len(counts) + 3))
    x = np.arange(len(counts))
    bottom = np.zeros(len(counts))
    palette = matplotlib.colormaps["tab10"]
    for reason in counts.columns:
        i = FAILURE_REASONS.index(reason) if reason in FAILURE_REASONS else len(FAILURE_REASONS)
        ax.bar(x, counts[reason], bottom=bottom, label=reason, color=palette(i % 10))
        bottom += counts[reason].to_numpy()
    for xi, failed, total in zip(x, bottom, summary["trials"], strict=True):
        ax.text(xi, failed, f"{int(failed)}/{int(total)}", ha="center", va="bottom", fontsize="small")
    ax.set_xticks(x, counts.index, rotation=30, ha="right")
    ax.set(xlabel="setting", ylabel="failed trials (count)", title=_title("Failure reasons per setting", label))
    ax.set_ylim(0, max(1.0, float(bottom.max(initial=0))) * 1.15)
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    if len(counts.columns):
        ax.legend(loc="best", fontsize="small")
    return fig


def plot_trial_topdown(examples: pd.DataFrame, point: int | None = None, label: str = "") -> Figure:
    """Top-down view (m, table frame) of one trial: true path, observations, the prediction at the decision,
    the IK candidates (feasible ○, infeasible ×), the chosen intercept, and the object and gripper at the grasp."""
    point = int(examples["point"].iloc[0]) if point is None else point
    rows = examples[examples["point"] == point]
    kind = {k: rows[rows["kind"] == k] for k in rows["kind"].unique()}
    empty = rows.iloc[:0]
    fig, ax = _figure(width=6.5, height=6.0)
    if len(truth := kind.get("truth", empty)):
        ax.plot(truth["x"], truth["y"], color="0.55", lw=1.2, label="true path")
    if len(obs := kind.get("observation", empty)):
        ax.scatter(obs["x"], obs["y"], s=6, color="tab:blue", label=f"observations ({len(obs)})")
    if len(pred := kind.get("prediction", empty)):
        ax.plot(pred["x"], pred["y"], ls="--", color="tab:orange", label="prediction at decision")
    candidates = kind.get("candidate", empty)
    feasible = candidates["feasible"].astype(bool)
    if feasible.any():
        good = candidates[feasible]
        ax.scatter(
            good["x"],
            good["y"],
            marker="o",
            facecolors="none",
            edgecolors="tab:green",
            s=40,
            label=f"feasible candidates ({len(good)})",
        )
    if (~feasible).any():
        bad = candidates[~feasible]
        ax.scatter(bad["x"], bad["y"], marker="x", color="tab:red", s=30, label=f"infeasible candidates ({len(bad)})")
    for name, marker, size, color, text in (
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
        title=_title(f"Top-down view of trial {trial}", label),
    )
    ax.legend(loc="best", fontsize="small")
    return fig


# -- saving ---------------------------------------------------------------------------------------------------


def figure_bytes(fig: Figure, fmt: str) -> bytes:
    """`fig` rendered as PNG (150 dpi) or PDF with fixed metadata, so the same figure gives the same bytes."""
    buffer = io.BytesIO()
    metadata = PNG_METADATA if fmt == "png" else PDF_METADATA
    fig.savefig(buffer, format=fmt, dpi=DPI, metadata=metadata)
    return buffer.getvalue()


def save_figure(fig: Figure, stem: str | Path) -> list[Path]:
    """Write `stem`.png and `stem`.pdf atomically; return both paths.

    The layout computed for the PNG is then fixed (layout engine 'none'), so the PDF has the same layout and is
    drawn once instead of twice.
    """
    stem = Path(stem)
    written = []
    for fmt in ("png", "pdf"):
        path = stem.parent / f"{stem.name}.{fmt}"
        atomic_write_bytes(path, figure_bytes(fig, fmt))
        fig.set_layout_engine("none")
        written.append(path)
    return written


def plot_all(sources: Sequence[Source], out_dir: str | Path) -> list[Path]:
    """Draw every figure the sources allow into `out_dir`; return the files written (PNG and PDF per figure).

    Fig. 4–6 per tpose source (the label in the name when there are several); Fig. 7 from trials at the paper's
    setting (linear, 0.1 m/s) if any, else all, at most MAX_SERIES settings; the success and failure plots over
    all summaries; prediction error over all trials (pooled per path type beyond MAX_SERIES settings); one
    top-down view per example trial.
    """
    out_dir = Path(out_dir)
    written: list[Path] = []
    for stem, draw in figure_plan(sources):
        fig = draw()
        written += save_figure(fig, out_dir / stem)
        fig.clear()  # pyplot-free figures need no close; clearing frees the artists at once
    return written


def figure_plan(sources: Sequence[Source]) -> list[tuple[str, Callable[[], Figure]]]:
    """(file stem, drawing function) for every figure the sources allow, in a stable order."""
    plan: list[tuple[str, Callable[[], Figure]]] = []
    tposes = [s for s in sources if s.tpose is not None]
    for s in tposes:
        suffix = f"_{s.slug}" if len(tposes) > 1 else ""
        plan += [
            (f"fig4_tpose{suffix}", partial(plot_tpose, s.tpose, s.display)),
            (f"fig5_offset{suffix}", partial(plot_offset, s.tpose, s.display)),
            (f"fig6_ik_time{suffix}", partial(plot_ik_time, s.tpose, s.display)),
        ]
    trials = combine(sources, "trials")
    if trials is not None:
        plan.append(("fig7_grasp_time", partial(plot_grasp_time, *_fig7_trials(trials))))
        if _has_horizon_errors(trials):
            by = next((b for b in ("setting", "family", "path") if trials[b].nunique() <= MAX_SERIES), "path")
            plan.append(("pred_error_vs_horizon", partial(plot_pred_error_vs_horizon, trials, by)))
    summary = combine(sources, "summary")
    if summary is not None:
        plan.append(("success_vs_speed", partial(plot_success_vs_speed, summary)))
        plan.append(("failure_reasons", partial(plot_failure_reasons, summary)))
    for s in sources:
        plan += _topdown_plan(s)
    return plan


def _has_horizon_errors(trials: pd.DataFrame) -> bool:
    columns = [c for _, c in horizon_columns(trials)]
    return bool(columns) and bool(trials[columns].notna().to_numpy().any())


def _fig7_trials(trials: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    """Fig. 7's trials (the paper's setting if present, else all; at most MAX_SERIES settings) and a title note."""
    chosen = paper_setting(trials)
    note = f"{PAPER_PATH} {PAPER_SPEED:g} m/s"
    if chosen.empty:
        chosen, note = trials, "all settings"
    settings = list(dict.fromkeys(chosen["setting"]))
    if len(settings) > MAX_SERIES:
        note = f"first {MAX_SERIES} of {len(settings)} settings"
        chosen = chosen[chosen["setting"].isin(settings[:MAX_SERIES])]
    return chosen, note


def _topdown_plan(source: Source) -> list[tuple[str, Callable[[], Figure]]]:
    """trial_topdown_<label>[_p<point>] for each setting of `source` with an example trial."""
    if source.examples is None:
        return []
    points = list(dict.fromkeys(source.examples["point"].astype(int)))
    labels = {}
    if source.summary is not None:
        labels = dict(enumerate(setting_labels(source.summary)))
    point = _representative_point(source, points)
    title = ", ".join(filter(None, [source.display, labels.get(point, "")]))
    return [(f"trial_topdown_{source.slug}", partial(plot_trial_topdown, source.examples, point, title))]


def _representative_point(source: Source, points: list[int]) -> int:
    """The setting a run's top-down figure shows: the one nearest the paper's speed, else the first."""
    if source.summary is None or "speed" not in source.summary.columns:
        return points[0]
    speed = source.summary["speed"].astype(float)
    candidates = [p for p in points if p < len(speed)]
    if not candidates:
        return points[0]
    return min(candidates, key=lambda p: (abs(speed.iloc[p] - PAPER_SPEED), p))
