"""The dgrasp command line: Typer declarations over dgrasp.cli.commands, which does the work. Exit codes and one-line
errors are dgrasp.cli.help's: 0 success; 1 an internal error (or every trial of a batch errored, or the disk
failed); 2 bad input (spec, option, path; nothing written); 3 some trials of a batch errored; 130 interrupted
(SIGINT or SIGTERM).
"""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from dgrasp import __version__
from dgrasp.cli import commands
from dgrasp.cli.help import CommandLine
from dgrasp.jobs import default_workers

app = typer.Typer(
    cls=CommandLine,
    name="dgrasp",
    help="Experiments on grasping objects that move along deterministic paths (headless PyBullet).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 120},
)

CORES = default_workers()
SpecArg = Annotated[
    Path, typer.Argument(metavar="SPEC", help="Experiment spec (YAML); docs/spec.md has every key.", show_default=False)
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--set", metavar="KEY=VALUE", help="Override a spec key by its dotted path (repeatable).", show_default=False
    ),
]


def out_option(command: str) -> object:
    default = f"results/<name>/{command}/"
    return typer.Option("--out", metavar="DIR", help="Output folder (a run folder).", show_default=default)


WorkersOpt = Annotated[
    int | None,
    typer.Option(
        "--workers",
        metavar="N",
        min=1,
        max=256,
        help="Worker processes, one thread each.",
        show_default=f"{CORES}, this machine's cores",
    ),
]
CacheOpt = Annotated[
    Path | None,
    typer.Option(
        "--cache",
        metavar="DIR",
        help="Folder of the auto-built t_pose tables (sets DGRASP_CACHE for the workers).",
        show_default="$DGRASP_CACHE, else ~/.cache/dgrasp",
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


def _version(value: bool) -> None:
    if value:
        typer.echo(f"dgrasp {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print dgrasp's version and exit."),
    ] = False,
) -> None:
    """Experiments on grasping objects that move along deterministic paths (headless PyBullet)."""


@app.command("sweep-tpose")
def sweep_tpose_cmd(
    spec: SpecArg,
    points: Annotated[int, typer.Option(metavar="N", min=2, max=10001, help="Number of y values.")] = 81,
    y_start: Annotated[float, typer.Option(metavar="Y", help="First y value, iteration 0 (m).")] = 0.4,
    y_end: Annotated[float, typer.Option(metavar="Y", help="Last y value (m).")] = -0.4,
    out: Annotated[str | None, out_option("sweep-tpose")] = None,
    workers: WorkersOpt = None,
    set_: SetOpt = None,
) -> None:
    """Measure t_pose(y): the pre-grasp-to-grasp move time across the belt. Writes DIR/tpose.csv."""
    raise typer.Exit(commands.sweep_tpose(spec, points, y_start, y_end, out, workers, set_))


@app.command("evaluate")
def evaluate_cmd(
    spec: SpecArg,
    trials: Annotated[
        int | None,
        typer.Option(metavar="N", min=1, max=100000, help="Trials per setting.", show_default="evaluate.trials"),
    ] = None,
    workers: WorkersOpt = None,
    backend: Annotated[Backend, typer.Option(help="Where trials run: local (process pool) or dask.")] = Backend.local,
    scheduler: Annotated[
        str | None,
        typer.Option(
            metavar="ADDR", help="Dask scheduler address, e.g. tcp://HOST:8786.", show_default="a LocalCluster"
        ),
    ] = None,
    out: Annotated[str | None, out_option("evaluate")] = None,
    cache: CacheOpt = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue: skip the trials finished in DIR/trials.jsonl.")
    ] = False,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Start over in a folder with finished trials (the old journal becomes trials.jsonl.bak); with "
            "--resume, drop the journal's bad lines instead of refusing.",
        ),
    ] = False,
    dry_run: Annotated[
        bool,
        typer.Option("--dry-run", help="Check everything and print the plan and its estimated time; write nothing."),
    ] = False,
    grid: Annotated[
        list[str] | None,
        typer.Option(
            "--grid",
            metavar="KEY=V1,V2,...",
            help="Sweep a spec key over values (YAML; ';' separates list values: predictor.degree=[0,1];[1,1]); "
            "paired keys vary together (path.direction,arm.pregrasp=-1,[0.7,0.3];1,[0.7,-0.3]); repeat for a cross "
            "product.",
            show_default=False,
        ),
    ] = None,
    set_: SetOpt = None,
) -> None:
    """Run many dynamic-grasp trials. Writes DIR/trials.csv (one row per trial) and DIR/summary.csv."""
    grid_, sets = tuple(grid or ()), tuple(set_ or ())
    args = commands.EvaluateArgs(
        spec, trials, workers, backend.value, scheduler, out, cache, resume, force, dry_run, grid_, sets
    )
    raise typer.Exit(commands.evaluate(args))


@app.command("validate")
def validate_cmd(spec: SpecArg, cache: CacheOpt = None, set_: SetOpt = None) -> None:
    """Check a spec and print it resolved, with its derived values (t_gripper, the path on the table, the run-up)."""
    raise typer.Exit(commands.validate(spec, set_, cache))


@app.command("plot")
def plot_cmd(
    run_dirs: Annotated[
        list[Path],
        typer.Argument(metavar="RUN_DIR", help="Run folders holding tpose.csv and/or trials.csv.", show_default=False),
    ],
    out: Annotated[
        str | None,
        typer.Option("--out", metavar="DIR", help="Figure folder.", show_default="RUN_DIR/figures (one RUN_DIR)"),
    ] = None,
) -> None:
    """Draw the paper's figures and ours (PNG and PDF) from run folders' CSVs alone."""
    raise typer.Exit(commands.plot(run_dirs, out))


@app.command("report")
def report_cmd(
    run_dirs: Annotated[list[Path], typer.Argument(help="Run folders (searched recursively).", show_default=False)],
    out: Annotated[Path, typer.Option("--out", help="The README to write (markdown).")] = Path("results/README.md"),
) -> None:
    """Rebuild the results README from run folders' CSVs, spec.yaml and run.json alone (runs no trial)."""
    raise typer.Exit(commands.report(run_dirs, out))


@app.command("trace")
def trace_cmd(
    spec: SpecArg,
    duration: Annotated[float, typer.Option(metavar="S", min=0.01, max=600, help="Sim seconds to record.")] = 5.0,
    out: Annotated[str | None, out_option("trace")] = None,
    set_: SetOpt = None,
) -> None:
    """Record the object's motion with no grasp. Writes DIR/trace.csv (t, x, y, z, yaw, x_ref, y_ref)."""
    raise typer.Exit(commands.trace(spec, duration, out, set_))


@app.command("render")
def render_cmd(
    spec: SpecArg,
    trial: Annotated[int, typer.Option(metavar="N", min=0, help="Trial index (same seed as in evaluate).")] = 0,
    out: Annotated[
        str | None,
        typer.Option(
            "--out",
            metavar="FILE",
            help="Animation file, .gif or .mp4.",
            show_default="results/<name>/render/trial<N>.gif",
        ),
    ] = None,
    fps: Annotated[float, typer.Option(metavar="F", min=1, max=60, help="Frames per second of the animation.")] = 20.0,
    size: Annotated[str, typer.Option(metavar="WxH", help="Frame size in pixels.")] = "480x360",
    camera: Annotated[CameraPreset, typer.Option(help="Camera preset.")] = CameraPreset.oblique,
    cache: CacheOpt = None,
    set_: SetOpt = None,
) -> None:
    """Re-run one trial and render it as an animated GIF (or MP4)."""
    args = commands.RenderArgs(spec, trial, out, fps, size, camera.value, cache, tuple(set_ or ()))
    raise typer.Exit(commands.render(args))


def main() -> None:
    """The `dgrasp` process: its standard streams made safe first (dgrasp.cli.streams), and its exit status kept
    from a Ctrl-C that arrives once the command has ended."""
    import signal
    import sys

    from dgrasp.cli.streams import guard_streams

    guard_streams()
    code = app(prog_name="dgrasp", standalone_mode=False)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    sys.exit(code)
