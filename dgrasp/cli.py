"""The dgrasp command line: a thin Typer layer over functions that return data. Exit codes live here only.

0 success; 1 an internal error or an engine not built yet; 2 bad input (spec, option, path); 130 interrupted.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer
from typer._click.exceptions import ClickException, UsageError  # typer 0.29 vendors click (pinned)
from typer.core import TyperGroup

from dgrasp.spec import ExperimentSpec, SpecError, load_spec


class _OneLineErrors(TyperGroup):
    """Click's usage errors as one line on stderr (exit 2), without the usage box."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        try:
            code = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except UsageError as exc:
            where = exc.ctx.command_path if exc.ctx is not None else "dgrasp"
            typer.echo(f"{where}: {exc.format_message()}", err=True)
            code = 2
        except ClickException as exc:
            typer.echo(f"dgrasp: {exc.format_message()}", err=True)
            code = exc.exit_code
        except typer.Abort:
            code = 130
        code = code if isinstance(code, int) else 0
        if standalone_mode:
            sys.exit(code)
        return code


app = typer.Typer(
    cls=_OneLineErrors,
    name="dgrasp",
    help="Experiments on grasping objects that move along deterministic paths (headless PyBullet).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

SpecArg = Annotated[Path, typer.Argument(help="Experiment spec (YAML); see README for every key.", show_default=False)]
SetOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        metavar="KEY=VALUE",
        help="Override a spec key by its dotted path (repeatable).",
        show_default=False,
    ),
]
OutOpt = Annotated[
    Path | None,
    typer.Option("--out", help="Output folder (default: results/<spec name>/<command>/)", show_default=False),
]
WorkersOpt = Annotated[
    int | None,
    typer.Option(
        "--workers",
        min=1,
        max=256,
        help="Worker processes (default: the number of cores).",
        show_default=False,
    ),
]


class Backend(str, Enum):
    local = "local"
    dask = "dask"


class CameraPreset(str, Enum):
    oblique = "oblique"
    side = "side"
    head = "head"
    top = "top"


def parse_size(text: str) -> tuple[int, int]:
    """'480x360' -> (480, 360); each side 16 to 4096 pixels."""
    w, sep, h = text.lower().partition("x")
    if not (sep and w.isdigit() and h.isdigit() and 16 <= int(w) <= 4096 and 16 <= int(h) <= 4096):
        raise ValueError(f"--size {text}: expected WxH in pixels, each 16 to 4096, e.g. 480x360")
    return int(w), int(h)


def fail(message: str, code: int = 2) -> typer.Exit:
    """Print one line on stderr and return the Exit to raise."""
    typer.echo(message, err=True)
    return typer.Exit(code)


def _engine(name: str):
    """Import dgrasp.<name>, or exit 1 saying plainly that this part is not built yet."""
    try:
        return importlib.import_module(f"dgrasp.{name}")
    except ModuleNotFoundError as exc:
        if exc.name != f"dgrasp.{name}":
            raise
        raise fail(f"dgrasp: inputs are valid, but the {name} engine (dgrasp/{name}.py) is not built yet", 1) from None


def _load(spec_path: Path, overrides: Sequence[str] | None) -> ExperimentSpec:
    try:
        return load_spec(spec_path, overrides or ())
    except SpecError as exc:
        raise fail(str(exc)) from None


def _out_dir(out: Path | None, spec: ExperimentSpec, command: str) -> Path:
    from dgrasp.results import default_out_dir

    path = out if out is not None else default_out_dir(spec, command)
    if path.exists() and not path.is_dir():
        raise fail(f"--out {path}: exists and is not a directory")
    return path


@app.command("sweep-tpose")
def sweep_tpose_cmd(
    spec: SpecArg,
    points: Annotated[int, typer.Option(min=2, max=10001, help="Number of y values.")] = 81,
    y_start: Annotated[float, typer.Option(help="First y value, iteration 0 (m).")] = 0.4,
    y_end: Annotated[float, typer.Option(help="Last y value (m).")] = -0.4,
    out: OutOpt = None,
    workers: WorkersOpt = None,
    set_: SetOpt = None,
) -> None:
    """Measure t_pose(y): the pre-grasp-to-grasp move time across the belt. Writes DIR/tpose.csv."""
    s = _load(spec, set_)
    sweep = _engine("sweep")
    try:
        ys = sweep.y_values(points, y_start, y_end, s)
    except ValueError as exc:
        raise fail(f"{spec}: {exc}") from None
    out_dir = _out_dir(out, s, "sweep-tpose")
    frame = sweep.run_to_folder(s, ys, out_dir, workers=workers)
    typer.echo(sweep.summary_text(frame))


@app.command("evaluate")
def evaluate_cmd(
    spec: SpecArg,
    trials: Annotated[
        int | None,
        typer.Option(min=1, max=100000, help="Trials per setting (default: evaluate.trials).", show_default=False),
    ] = None,
    workers: WorkersOpt = None,
    backend: Annotated[Backend, typer.Option(help="Where trials run: local (process pool) or dask.")] = Backend.local,
    scheduler: Annotated[
        str | None, typer.Option(help="Dask scheduler address (default: a LocalCluster).", show_default=False)
    ] = None,
    out: OutOpt = None,
    resume: Annotated[bool, typer.Option("--resume", help="Skip trials already finished in DIR/trials.jsonl.")] = False,
    grid: Annotated[
        list[str] | None,
        typer.Option(
            "--grid",
            metavar="KEY=V1,V2,...",
            help="Sweep a spec key over values; repeat for a cross product.",
            show_default=False,
        ),
    ] = None,
    set_: SetOpt = None,
) -> None:
    """Run many dynamic-grasp trials. Writes DIR/trials.csv (one row per trial) and DIR/summary.csv."""
    s = _load(spec, set_)
    evaluate = _engine("evaluate")
    try:
        points = evaluate.grid_points(s, grid or ())
    except SpecError as exc:
        raise fail(str(exc)) from None
    try:
        evaluate.check_feasible(points)
    except SpecError as exc:
        raise fail(str(exc)) from None
    for warning in evaluate.convergence_warnings(points):
        typer.echo(warning, err=True)
    out_dir = _out_dir(out, s, "evaluate")
    result = evaluate.run_to_folder(
        s,
        points,
        out_dir,
        trials=trials or s.evaluate.trials,
        workers=workers,
        backend=backend.value,
        scheduler=scheduler,
        resume=resume,
        argv=sys.argv,
    )
    if result.interrupted:
        typer.echo(f"interrupted; finished trials are kept. Resume with:\n  {result.resume_command}", err=True)
        raise typer.Exit(130)
    typer.echo(evaluate.summary_text(result.summary))


@app.command("plot")
def plot_cmd(
    run_dirs: Annotated[
        list[Path],
        typer.Argument(help="Run folders holding tpose.csv and/or trials.csv.", show_default=False),
    ],
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Figure folder (default: results/figures/)", show_default=False),
    ] = None,
) -> None:
    """Draw the paper's figures and ours (PNG and PDF) from run folders' CSVs alone."""
    plots = _engine("plots")
    try:
        sources = plots.find_sources(run_dirs)
    except plots.NoResultsError as exc:
        raise fail(str(exc)) from None
    written = plots.plot_all(sources, out or Path("results") / "figures")
    for path in written:
        typer.echo(str(path))


@app.command("report")
def report_cmd(
    run_dirs: Annotated[list[Path], typer.Argument(help="Run folders (searched recursively).", show_default=False)],
    out: Annotated[Path, typer.Option("--out", help="The README to write (markdown).")] = Path("results/README.md"),
) -> None:
    """Rebuild the results README from run folders' CSVs, spec.yaml and run.json alone (runs no trial)."""
    report = _engine("report")
    if out.is_dir():
        raise fail(f"--out {out}: is a directory; expected a markdown file")
    try:
        typer.echo(str(report.build_readme(run_dirs, out)))
    except report.NoResultsError as exc:
        raise fail(str(exc)) from None


@app.command("trace")
def trace_cmd(
    spec: SpecArg,
    duration: Annotated[float, typer.Option(min=0.01, max=600, help="Sim seconds to record.")] = 5.0,
    out: OutOpt = None,
    set_: SetOpt = None,
) -> None:
    """Record the object's motion with no grasp. Writes DIR/trace.csv (t, x, y, z, yaw, x_ref, y_ref)."""
    s = _load(spec, set_)
    trace = _engine("trace")
    out_dir = _out_dir(out, s, "trace")
    frame = trace.run_to_folder(s, duration, out_dir)
    typer.echo(trace.summary_text(frame))


@app.command("render")
def render_cmd(
    spec: SpecArg,
    trial: Annotated[int, typer.Option(min=0, help="Trial index (same seed as in evaluate).")] = 0,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            help="Animation file, .gif or .mp4 (default: results/<name>/render/trial<N>.gif).",
            show_default=False,
        ),
    ] = None,
    fps: Annotated[float, typer.Option(min=1, max=60, help="Frames per second of the animation.")] = 20.0,
    size: Annotated[str, typer.Option(help="Frame size WxH in pixels.")] = "480x360",
    camera: Annotated[CameraPreset, typer.Option(help="Camera preset.")] = CameraPreset.oblique,
    set_: SetOpt = None,
) -> None:
    """Re-run one trial and render it as an animated GIF (or MP4)."""
    try:
        width, height = parse_size(size)
    except ValueError as exc:
        raise fail(str(exc)) from None
    s = _load(spec, set_)
    path = out if out is not None else Path("results") / s.name / "render" / f"trial{trial}.gif"
    if path.suffix.lower() not in (".gif", ".mp4"):
        raise fail(f"--out {path}: the animation must be a .gif or .mp4 file")
    if path.is_dir():
        raise fail(f"--out {path}: is a directory; expected a .gif or .mp4 file")
    render = _engine("render")
    try:
        render.check_output(path)
    except ValueError as exc:
        raise fail(f"--out {path}: {exc}") from None
    info = render.render_trial(s, trial, path, fps=fps, width=width, height=height, camera=camera.value)
    typer.echo(render.summary_text(info))


def main() -> None:  # pragma: no cover - `python -m dgrasp`
    app()
