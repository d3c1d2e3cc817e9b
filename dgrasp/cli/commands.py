"""The bodies of the CLI's commands: plain functions over the engines. They print their results, return the exit
status, and raise SpecError or InputError for bad input (the CLI turns those into one line and exit 2).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import typer

from dgrasp.errors import FRAME_SIDE_PX, InputError, checked_frame_size
from dgrasp.failures import Failure
from dgrasp.files import writable_parent
from dgrasp.runs import preflight
from dgrasp.runs.folders import default_out_dir, locked_run
from dgrasp.runs.lock import check_free
from dgrasp.spec import ExperimentSpec, SpecError, load_spec
from dgrasp.spec.grid import load_for_grid
from dgrasp.tpose import cache as tables


def load(spec_path: Path, overrides: Sequence[str] | None) -> ExperimentSpec:
    return load_spec(spec_path, overrides or ())


def run_dir(out: str | None, spec: ExperimentSpec, command: str) -> Path:
    """--out, or results/<spec name>/<command>/; checked (it writes nothing)."""
    path = preflight.out_path(out) or default_out_dir(spec, command)
    preflight.check_out_dir(path, command)
    return path


def sweep_tpose(spec_path: Path, points: int, y_start: float, y_end: float, out, workers, sets) -> int:
    from dgrasp.runs.measurements import UnusableTable, sweep_to_folder
    from dgrasp.tpose import sweep

    s = load(spec_path, sets)
    try:
        ys = sweep.y_values(points, y_start, y_end, s)
    except ValueError as exc:
        raise InputError(f"{spec_path}: {exc}") from None
    out_dir = run_dir(out, s, "sweep-tpose")
    check_free(out_dir)  # a held folder is refused before the pre-grasp's IK
    preflight.check_pregrasp([s], str(spec_path) if not sets else f"{spec_path} (with --set)")
    try:
        with locked_run(out_dir, sys.argv):
            frame = sweep_to_folder(s, ys, out_dir, workers=workers)
    except UnusableTable as exc:
        typer.echo(f"dgrasp sweep-tpose: {exc}; see {out_dir / 'run.json'}", err=True)
        return 1
    typer.echo(sweep.summary_text(frame))
    return 0


@dataclass(frozen=True)
class EvaluateArgs:
    """The options of `dgrasp evaluate`, as given."""

    spec: Path
    trials: int | None = None
    workers: int | None = None
    backend: str = "local"
    scheduler: str | None = None
    out: str | None = None
    cache: Path | None = None
    resume: bool = False
    force: bool = False
    dry_run: bool = False
    grid: tuple[str, ...] = ()
    sets: tuple[str, ...] = ()


def evaluate(a: EvaluateArgs) -> int:
    """`dgrasp evaluate`: check everything, then run (or, with --dry-run, describe) the batch."""
    from dgrasp import jobs as runner
    from dgrasp.cli import describe as validate
    from dgrasp.runs import batch as engine

    s = load_for_grid(a.spec, a.sets, a.grid)
    out_dir = preflight.out_path(a.out) or default_out_dir(s, "evaluate")
    preflight.use_cache(a.cache)
    points = engine.grid_points(s, a.grid)
    trials = a.trials or s.evaluate.trials
    opts = engine.BatchOptions(trials, a.workers, a.backend, a.scheduler, a.resume, a.force, tuple(sys.argv))
    source = str(a.spec) if not a.sets else f"{a.spec} (with --set)"
    batch = engine.plan(s, points, out_dir, opts, source)
    for warning in batch.warnings:
        typer.echo(warning, err=True)
    if a.dry_run:
        workers = a.workers or runner.default_workers()
        prepared = batch.prepared
        text = validate.dry_run_text(points, trials, out_dir, workers, len(prepared.records), prepared.notes)
        typer.echo(text)
        return 0
    with runner.interrupt_once():  # a Ctrl-C pressed again while the run ends still lets it say how to resume
        result = engine.run(batch)
        return _evaluated(result, out_dir)


def _evaluated(result, out_dir: Path) -> int:
    """What `evaluate` says of a finished (or interrupted) batch, and its exit status."""
    from dgrasp.runs import batch as engine

    if result.interrupted:
        typer.echo(f"dgrasp: interrupted; the finished trials are kept; resume with: {result.resume_command}", err=True)
        return 130
    typer.echo(engine.summary_text(result.summary))
    refused = refused_text(out_dir / "trials.csv")
    if refused:
        typer.echo(refused)
    if result.all_errored:
        typer.echo(
            f"dgrasp evaluate: all {result.ran} trials errored ({result.first_error}); see {out_dir}/trials.csv",
            err=True,
        )
        return 1
    if result.errored:
        typer.echo(
            f"dgrasp evaluate: {result.errored} of {result.ran} trials errored, the rest are results (the first: "
            f"{result.first_error}); see {out_dir}/trials.csv",
            err=True,
        )
        return 3
    return 0


def refused_text(trials_csv: Path) -> str:
    """How many trials were refused before they ran because no grasp fits the object (`ungraspable`), or ""."""
    import pandas as pd

    if not trials_csv.is_file():
        return ""
    frame = pd.read_csv(trials_csv, keep_default_na=False)
    refused = frame[frame["failure_reason"] == "ungraspable"]
    if refused.empty:
        return ""
    return f"refused as ungraspable: {len(refused)} of {len(frame)} trials ({refused['detail'].iloc[0]})"


def validate(spec_path: Path, sets: Sequence[str] | None, cache: Path | None = None) -> int:
    """`dgrasp validate`: the resolved spec and its derived values, or the first error."""
    from dgrasp.cli import describe as text
    from dgrasp.runs import batch as engine

    s = load(spec_path, sets)
    source = str(spec_path) if not sets else f"{spec_path} (with --set)"
    preflight.use_cache(cache)
    preflight.check_camera(s, source)
    preflight.check_controller(s, source)
    point = engine.GridPoint(s)
    tables.check_tables([s])
    preflight.check_pregrasp([s], source)
    engine.check_feasible([point], workers=1, source=source)
    typer.echo(text.describe(s, spec_path, text.table_text(s)))
    return 0


def report(run_dirs: Sequence[Path], out: Path) -> int:
    """`dgrasp report`: results/README.md from run folders alone."""
    from dgrasp.report import readme as engine

    out = Path(out)
    if out.is_dir():
        raise InputError(f"--out {out}: is a directory; expected a markdown file")
    if out.exists() and not out.is_file():
        raise InputError(f"--out {out}: exists and is not a regular file")
    folder = next(p for p in out.absolute().parents if p.exists())
    if not folder.is_dir():
        raise InputError(f"--out {out}: {folder} is not a directory")
    if not os.access(folder, os.W_OK | os.X_OK):  # a read-only mount refuses root too
        raise InputError(f"--out {out}: {folder} is not writable")
    try:
        typer.echo(str(engine.build_readme(run_dirs, out)))
    except engine.NoResultsError as exc:
        raise InputError(str(exc)) from None
    except OSError as exc:  # after the checks: a full disk, an immutable file, a folder that cannot be listed
        raise InputError(f"{exc.filename or out}: {exc.strerror or exc}") from None
    return 0


def plot(run_dirs: Sequence[Path], out: str | None) -> int:
    """`dgrasp plot`: figures from run folders; by default into figures/ of the one folder given."""
    from dgrasp.report import plots

    out_dir = preflight.out_path(out)
    if out_dir is None:
        if len(run_dirs) != 1:
            raise InputError(f"plot: {len(run_dirs)} run folders; name the figure folder with --out DIR")
        out_dir = Path(run_dirs[0]) / "figures"
    preflight.check_out_dir(out_dir)
    try:
        sources = plots.find_sources(run_dirs)
    except plots.NoResultsError as exc:
        raise InputError(str(exc)) from None
    for path in plots.plot_all(sources, out_dir):
        typer.echo(str(path))
    return 0


def trace(spec_path: Path, duration: float, out: str | None, sets) -> int:
    from dgrasp.runs.measurements import trace_to_folder
    from dgrasp.trial import trace as engine

    s = load(spec_path, sets)
    out_dir = run_dir(out, s, "trace")
    with locked_run(out_dir, sys.argv):
        frame = trace_to_folder(s, duration, out_dir)
    typer.echo(engine.summary_text(frame))
    return 0


@dataclass(frozen=True)
class RenderArgs:
    spec: Path
    trial: int = 0
    out: str | None = None
    fps: float = 20.0
    size: str = "480x360"
    camera: str = "oblique"
    cache: Path | None = None
    sets: tuple[str, ...] = ()


def render(a: RenderArgs) -> int:
    """`dgrasp render`: one trial as a GIF or MP4 (the t_pose table is made first, with its own progress bar)."""
    from dgrasp import render as engine

    width, height = parse_size(a.size)
    s = load(a.spec, a.sets)
    path = preflight.out_path(a.out) or Path("results") / s.name / "render" / f"trial{a.trial}.gif"
    if path.is_dir():
        raise InputError(f"--out {path}: is a directory; expected a .gif or .mp4 file")
    try:
        engine.check_output(path)
    except ValueError as exc:
        raise InputError(f"--out {path}: {exc}") from None
    writable_parent(path.parent, "--out")
    preflight.use_cache(a.cache)
    preflight.check_camera(s, str(a.spec))
    preflight.check_controller(s, str(a.spec))
    tables.check_tables([s])
    preflight.check_pregrasp([s], str(a.spec))
    tables.prepare_tables([s])
    try:
        info = engine.render_trial(s, a.trial, path, fps=a.fps, width=width, height=height, camera=a.camera)
    except engine.NothingToRender as exc:  # the trial fails at its set-up (an object too wide to grasp, ...)
        source = str(a.spec) if not a.sets else f"{a.spec} (with --set)"
        key = "object" if exc.result.failure_reason == Failure.UNGRASPABLE.value else ""
        raise SpecError(source, key, str(exc)) from None
    typer.echo(engine.summary_text(info))
    return 0


def parse_size(text: str) -> tuple[int, int]:
    """'480x360' -> (480, 360); each side within dgrasp.errors.FRAME_SIDE_PX (16 to 4096 pixels)."""
    w, sep, h = text.lower().partition("x")
    lo, hi = FRAME_SIDE_PX
    sides = (w, h) if sep and all(side.isascii() and side.isdigit() and len(side) <= 5 for side in (w, h)) else ()
    try:
        return checked_frame_size(tuple(int(side) for side in sides), "--size")
    except InputError:
        shown = text if len(text) <= 40 else text[:39] + "…"
        raise InputError(f"--size {shown}: expected WxH in pixels, each {lo} to {hi}, e.g. 480x360") from None
