"""`make reproduce`: regenerate results/ from experiments/studies.yaml — the t_pose sweeps, the evaluations, the
pictures, the figures and results/README.md. Every study is an ordinary run folder, the same as the CLI would write,
and its run.json records the tier that made it.

Tiers (`--tier`): `paper` (`make reproduce`: the paper's figures and the headline settings), `all` (`make
reproduce-all`: every study, the paper's included), `full` (`make reproduce-full`: the headline settings at 500
trials). `--trials N` sets the trials of every study run; `--estimate` times ESTIMATE_TRIALS trials of each setting
and prints what each study would cost; `--costs` prints what each run folder took.

Exit status: 0 done; 3 done, but some trials errored (the studies are named); 130 interrupted (the study's finished
trials are kept); 1 and 2 as dgrasp's.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from dgrasp import jobs as runner
from dgrasp.errors import InputError, StorageError
from dgrasp.render import pictures
from dgrasp.report import plots
from dgrasp.report import readme as report
from dgrasp.runs import batch as evaluate
from dgrasp.runs.measurements import sweep_to_folder
from dgrasp.spec import SpecError, load_spec, parse_yaml
from dgrasp.spec.grid import load_for_grid
from dgrasp.tpose import sweep

EXPERIMENTS = Path("experiments")
STUDIES_FILE = EXPERIMENTS / "studies.yaml"
RESULTS = Path("results")
TIERS = {"paper": ("paper",), "all": ("paper", "all"), "full": ("full",)}  # what each --tier runs
MIN_TRIALS = 25  # a study runs enough trials to read a rate from


@dataclass(frozen=True)
class Study:
    """One evaluation: a spec under experiments/, its --grid and --set options, trials per setting, the run folder
    under results/ and the tier that runs it."""

    spec: str
    out: str
    grid: tuple[str, ...] = ()
    sets: tuple[str, ...] = field(default_factory=tuple)
    trials: int = MIN_TRIALS
    tier: str = "all"


@dataclass(frozen=True)
class Sweep:
    """A t_pose sweep of experiments/tpose.yaml with --set options, into results/<out>."""

    out: str
    sets: tuple[str, ...] = ()
    tier: str = "paper"


@dataclass(frozen=True)
class PlaneCheck:
    """The t_pose plane's lookup against `samples` executed moves of `spec`, into results/<out>."""

    out: str
    spec: str
    samples: int
    tier: str = "all"


@dataclass(frozen=True)
class Studies:
    """experiments/studies.yaml: the sweeps, the plane check, the studies and the objects pictured in objects.png
    (name: --set options on linear.yaml)."""

    sweeps: tuple[Sweep, ...]
    plane_check: PlaneCheck
    studies: tuple[Study, ...]
    objects: dict[str, tuple[str, ...]]

    def of(self, tier: str) -> tuple[Study, ...]:
        return tuple(s for s in self.studies if s.tier in TIERS[tier])


def _record(cls, item, where: str, path: Path = STUDIES_FILE):
    """A dataclass from a YAML mapping, its lists as tuples; InputError naming the file and the key otherwise."""
    names = {f.name for f in dataclasses.fields(cls)}
    if not isinstance(item, dict) or set(item) - names:
        extra = sorted(set(item) - names) if isinstance(item, dict) else []
        raise InputError(f"{path}: {where}: expected a mapping of {', '.join(sorted(names))}; got {extra or item}")
    try:
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in item.items()})
    except TypeError as exc:
        raise InputError(f"{path}: {where}: {exc}") from None


def read_studies(path: Path = STUDIES_FILE) -> Studies:
    """Every study of experiments/studies.yaml, checked: known keys, tiers, at least MIN_TRIALS trials."""
    try:
        data = parse_yaml(path.read_text(), str(path))  # YAML 1.2, as a spec is read
        return _studies(data, path)
    except SpecError as exc:
        raise InputError(str(exc)) from None
    except OSError as exc:
        raise InputError(f"{path}: {type(exc).__name__}: {exc}".splitlines()[0]) from None
    except (KeyError, TypeError, AttributeError) as exc:
        raise InputError(f"{path}: a section is missing or malformed ({type(exc).__name__}: {exc})") from None


def _studies(data: dict, path: Path) -> Studies:
    studies = tuple(_record(Study, s, f"studies[{i}]", path) for i, s in enumerate(data["studies"]))
    for i, s in enumerate(studies):
        if s.tier not in {t for tiers in TIERS.values() for t in tiers} or s.trials < MIN_TRIALS:
            raise InputError(f"{path}: studies[{i}] ({s.out}): tier {s.tier!r}, trials {s.trials}")
    pics = data["pictures"]
    randoms = pics["random_urdfs"]
    objects = {name: tuple(sets) for name, sets in pics.items() if name != "random_urdfs"}
    scale = randoms["scale"]
    for i in randoms["indices"]:
        objects[f"random {i:03d}"] = ("object.shape=random_urdf", f"object.index={i}", f"object.scale={scale}")
    return Studies(
        tuple(_record(Sweep, s, f"sweeps[{i}]", path) for i, s in enumerate(data["sweeps"])),
        _record(PlaneCheck, data["plane_check"], "plane_check", path),
        studies,
        objects,
    )


@dataclass(frozen=True)
class Where:
    """Where the studies run and write: the results folder, worker processes, the backend and its scheduler."""

    results: Path = RESULTS
    workers: int | None = None
    backend: str = "local"
    scheduler: str | None = None


def run_plane_check(check: PlaneCheck, where: Where) -> None:
    """results/tpose-plane/lookup.csv: the plane's lookup vs executed moves at random (x, y, yaw)."""
    from dgrasp.files import atomic_write_csv
    from dgrasp.runs.folders import RunFolder
    from dgrasp.tpose import cache
    from dgrasp.tpose import plane as tpose_plane

    spec = load_spec(EXPERIMENTS / check.spec)
    out = where.results / check.out
    run = RunFolder(out, "tpose-plane", spec).start()
    plane = cache.plane(spec, workers=where.workers)
    frame = tpose_plane.lookup_check(spec, plane, check.samples, workers=where.workers)
    atomic_write_csv(out / "lookup.csv", frame)
    run.finish("ok", samples=len(frame), tier=check.tier)
    print(f"\n{check.out}: {tpose_plane.lookup_summary(frame)}", flush=True)


def run_sweep(s: Sweep, where: Where) -> None:
    spec = load_spec(EXPERIMENTS / "tpose.yaml", s.sets)
    ys = sweep.y_values(81, 0.4, -0.4, spec)
    frame = sweep_to_folder(spec, ys, where.results / s.out, workers=where.workers, tier=s.tier)
    print(f"\n{s.out}: {sweep.summary_text(frame)}", flush=True)


def study_points(study: Study) -> list:
    return evaluate.grid_points(load_for_grid(EXPERIMENTS / study.spec, study.sets, study.grid), study.grid)


def run_study(study: Study, where: Where) -> evaluate.EvalResult:
    """One study into results/<out>, as `dgrasp evaluate ... --force` would run it (the argv run.json records)."""
    spec = load_for_grid(EXPERIMENTS / study.spec, study.sets, study.grid)
    out = where.results / study.out
    argv = ["dgrasp", "evaluate", str(EXPERIMENTS / study.spec), "--out", str(out), "--trials", str(study.trials)]
    argv += [a for g in study.grid for a in ("--grid", g)] + [a for s in study.sets for a in ("--set", s)]
    opts = evaluate.BatchOptions(
        study.trials, where.workers, where.backend, where.scheduler, force=True, argv=tuple(argv), tier=study.tier
    )
    batch = evaluate.plan(spec, study_points(study), out, opts, str(EXPERIMENTS / study.spec))
    for warning in batch.warnings:
        print(f"{study.out}: {warning}", flush=True)
    result = evaluate.run(batch)
    if not result.interrupted:
        print(f"\n{study.out}:\n{evaluate.summary_text(result.summary)}", flush=True)
    return result


def run_media(results: Path, workers: int, objects: dict[str, tuple[str, ...]] | None = None) -> None:
    """scene.png, the trial GIFs and (given `objects`) objects.png, on `workers` processes."""
    print(flush=True)
    for line in pictures.draw_pictures(results, workers, objects):
        print(line, flush=True)


def run_figures(results: Path = RESULTS, workers: int = 1) -> None:
    """The figures (`dgrasp plot results`, drawn by `workers` processes), then results/README.md exactly as
    `dgrasp report results` writes it."""
    figures = results / "figures"
    written = plots.plot_all(plots.find_sources([results]), figures, workers)
    report.build_readme([results], results / "README.md", figures)
    print(f"\n{len(written)} figure files in {figures}; {results / 'README.md'} written", flush=True)


ESTIMATE_TRIALS = 2  # timed trials per setting for --estimate (after one that warms the setting's resources)


def estimate(studies: Sequence[Study], workers: int) -> str:
    """What each study costs: ESTIMATE_TRIALS trials of each of its settings timed here, one after another,
    scaled to its trial count; as a table of CPU seconds and of wall seconds on `workers` processes."""
    from dgrasp.trial.run import run_trial

    rows, total = [], 0.0
    for study in studies:
        points = study_points(study)
        cpu = 0.0
        for point in points:
            run_trial(point.spec, 0)
            start = time.perf_counter()
            for trial in range(1, 1 + ESTIMATE_TRIALS):
                run_trial(point.spec, trial)
            cpu += (time.perf_counter() - start) / ESTIMATE_TRIALS * study.trials
        total += cpu
        rows.append(f"| {study.out} | {len(points)} | {study.trials} | {cpu:.0f} | {cpu / workers:.0f} |")
        print(rows[-1], flush=True)
    head = f"| study | settings | trials each | CPU s | wall s on {workers} |\n|---|---|---|---|---|"
    return "\n".join([head, *rows, f"| all | | | {total:.0f} | {total / workers:.0f} |"])


def measured_costs(results: Path) -> str:
    """What each run folder under `results` took, from its run.json (start and end, wall seconds on the workers it
    ran on), in the order they ran; and the span from the first start to the last end."""
    import datetime
    import json

    runs = []
    for path in results.rglob("run.json"):
        info = json.loads(path.read_text())
        if "start" in info and "end" in info:
            start, end = (datetime.datetime.fromisoformat(info[k]) for k in ("start", "end"))
            runs.append((start, end, path.parent.relative_to(results).as_posix(), info))
    runs.sort(key=lambda run: run[0])
    rows = [
        f"| {name} | {info.get('points', '')} | {info.get('trials', '')} | {(end - start).total_seconds():.0f} |"
        for start, end, name, info in runs
    ]
    busy = sum((end - start).total_seconds() for start, end, _, _ in runs)
    span = (runs[-1][1] - runs[0][0]).total_seconds() if runs else 0.0
    head = "| run folder | settings | trials each | wall s |\n|---|---|---|---|"
    tail = f"| all runs | | | {busy:.0f} (first start to last end: {span:.0f}) |"
    return "\n".join([head, *rows, tail])


def _picked(study: Study, wanted: str) -> bool:
    """--only: a study's folder, or a folder above it ("forgetting/" or "forgetting")."""
    return study.out == wanted or study.out.startswith(wanted.rstrip("/") + "/")


def select(plan: Studies, tier: str | None, only: str | None) -> tuple[Study, ...]:
    """The studies to run: those of `tier` (default paper), narrowed to `only`'s folders (comma-separated; then
    from every tier unless one is named). ValueError for a folder no study of them has."""
    studies = plan.studies if only and tier is None else plan.of(tier or "paper")
    if not only:
        return studies
    wanted = only.split(",")
    unknown = [w for w in wanted if not any(_picked(s, w) for s in studies)]
    if unknown:
        raise ValueError(f"--only: no study {', '.join(unknown)}" + (f" in tier {tier}" if tier else ""))
    return tuple(s for s in studies if any(_picked(s, w) for w in wanted))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dgrasp.reproduce", description=__doc__)
    parser.add_argument(
        "--tier", choices=tuple(TIERS), default=None, help="which studies (default: paper; with --only: any tier)"
    )
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    parser.add_argument("--media-only", action="store_true", help="only scene.png and the GIFs (and the README)")
    parser.add_argument("--trials", type=int, default=None, help="trials per setting of every study run")
    parser.add_argument("--estimate", action="store_true", help="print what each study costs; run none")
    parser.add_argument("--costs", action="store_true", help="print what each run folder of --out took; run none")
    parser.add_argument("--backend", choices=("local", "dask"), default="local", help="where trials run")
    parser.add_argument("--scheduler", default=None, help="Dask scheduler address (with --backend dask)")
    parser.add_argument("--out", type=Path, default=RESULTS, help="the results folder (default: results)")
    parser.add_argument(
        "--only", default=None, help="only these studies (folders, or folders above them; comma-separated)"
    )
    args = parser.parse_args(argv)
    where = Where(args.out, args.workers, args.backend, args.scheduler)
    if args.costs:
        print(measured_costs(where.results))
        return 0
    start = time.perf_counter()
    try:
        plan = read_studies()
    except InputError as exc:
        parser.exit(2, f"dgrasp: {exc}\n")
    tier = args.tier or "paper"
    try:
        studies = select(plan, args.tier, args.only)
    except ValueError as exc:
        parser.error(str(exc))
    if args.trials:
        studies = tuple(dataclasses.replace(s, trials=args.trials) for s in studies)
    if args.estimate:
        print(estimate(studies, args.workers or runner.default_workers()))
        return 0
    workers = args.workers or runner.default_workers()
    everything = not args.only and tier != "full"
    if args.media_only:
        run_media(where.results, workers)
        _figures_or_note(where.results, workers)
        return 0
    for s in plan.sweeps if everything else ():
        if s.tier in TIERS[tier]:
            run_sweep(s, where)
    if everything and plan.plane_check.tier in TIERS[tier]:
        run_plane_check(plan.plane_check, where)
    status = run_studies(studies, where)
    if status == 130:
        return status
    if everything:
        run_media(where.results, workers, plan.objects if tier == "all" else None)
    run_figures(where.results, workers)
    print(f"reproduce --tier {tier}: done in {time.perf_counter() - start:.0f} s", flush=True)
    return status


def run_studies(studies: Sequence[Study], where: Where) -> int:
    """Run each study; 130 at the first interrupted one, else 3 if trials errored in some (named on stderr), else 0."""
    errored = []
    for study in studies:
        result = run_study(study, where)
        if result.interrupted:
            print(f"interrupted in {study.out}; its finished trials are kept ({result.resume_command})", flush=True)
            return 130
        if result.errored:
            errored.append(f"{study.out} ({result.errored} of {result.ran}; the first: {result.first_error})")
    if errored:
        print(f"reproduce: trials errored in {len(errored)} studies: {'; '.join(errored)}", file=sys.stderr, flush=True)
        return 3
    return 0


def _figures_or_note(results: Path, workers: int) -> None:
    try:
        run_figures(results, workers)
    except plots.NoResultsError as exc:
        print(f"{exc}; {results / 'README.md'} not written", flush=True)


def command(argv: list[str] | None = None) -> int:
    """main() as a process: standard streams that cannot fail it, bad input as one line (exit 2), a failed disk as
    one line (exit 1), Ctrl-C as 130."""
    from dgrasp.cli.streams import guard_streams

    guard_streams()
    try:
        return main(argv)
    except (SpecError, InputError) as exc:
        print(exc, file=sys.stderr, flush=True)
        return 2
    except StorageError as exc:
        print(f"dgrasp: {exc}", file=sys.stderr, flush=True)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(command())
