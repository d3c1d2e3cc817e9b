"""`make reproduce`: regenerate results/ from experiments/ — the t_pose sweep, the evaluations, the figures and
results/README.md. Every study here is an ordinary run folder, the same as the CLI would write.

`--full` (`make reproduce-full`) runs the headline settings instead, FULL_TRIALS trials each for every controller
(results/full/), then the figures and README of everything under results/. `--trials N` sets the trials of every
study run; `--estimate` runs ESTIMATE_TRIALS trials of each setting and prints what each study would cost.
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
from dgrasp.render import pictures
from dgrasp.report import plots
from dgrasp.report import readme as report
from dgrasp.runs import batch as evaluate
from dgrasp.runs.measurements import sweep_to_folder
from dgrasp.spec import load_spec
from dgrasp.tpose import sweep

EXPERIMENTS = Path("experiments")
RESULTS = Path("results")
SPEEDS = "path.speed=0.05,0.1,0.2,0.3,0.5"
FAST_SPEEDS = "path.speed=0.7,1.0"  # the belt beyond the intercept controller's reach: grasping on the move
FAST_SIDES = "path.direction,arm.pregrasp=-1,[0.7,0.3];1,[0.7,-0.3]"  # the arm waits upstream either way
CONTROLLERS = "controller.type=intercept,track"
CAMERA = ("observer.type=camera", "observer.noise_std=0", "observer.rate_hz=30")
# How slow may planning be? Per-solve IK cost from dgrasp's measured 0.5 ms to the paper's TRAC-IK mean of 94 ms; the
# IK budget per candidate is raised to 2 s so that only the charged time, not the timeout, decides.
COSTS = "planner.ik_call_s=0.0005,0.002,0.01,0.094"
COST_SETS = ("planner.ik_timeout=2",)
LAMBDAS = "predictor.lam=1.0,0.995,0.98,0.95"
MEMORIES = "predictor.memory_s=0.5,1,2"
DETECTOR = "predictor.detector=off,cusum"
# The profiles of the forgetting study: the spec and its --set options. The step's time is drawn per trial in
# [0.3, 1.5] s (path.profile.at: [0.3, 1.5] in profiles.yaml).
PROFILE_STUDIES = {
    "constant": ("linear.yaml", ()),
    "step-up": ("profiles.yaml", ()),
    "step-down": ("profiles.yaml", ("path.speed=0.3", "path.profile.to=0.1")),
    "segments": ("segments.yaml", ()),
    "random": ("random_speed.yaml", ()),
}
VARY = "path.profile.type=constant,segments"
# The studies of changing speeds are screens of their grids, a few trials a point, so that they stay cheap (README:
# what each costs); the 25-trial floors of issue 17 are separate runs (docs/profiles.md).
SCREEN_TRIALS = 2


# The object study (issue 18): shapes beyond the cube at 0.2 m/s, and random_urdfs drawn by a fixed seed at a scale
# that lets most fit the Panda's 8 cm opening (at 0.6, 18 of these 20 do; the other two are refused as ungraspable).
OBJECT_SETS = {
    "cuboid": ("object.shape=cuboid", "object.dims=[0.03,0.06,0.05]"),
    "cylinder": ("object.shape=cylinder", "object.radius=0.025", "object.height=0.08"),
    "duck": ("object.shape=mesh", "object.urdf=duck_vhacd.urdf"),
}
RANDOM_SEED, RANDOM_SCALE = 18, 0.6
RANDOM_INDICES = (81, 122, 209, 276, 361, 392, 474, 559, 562, 574, 640, 688, 705, 735, 782, 855, 876, 951, 960, 998)
RANDOM_SETS = ("object.shape=random_urdf", f"object.index={RANDOM_INDICES[0]}", f"object.scale={RANDOM_SCALE}")
OBJECT_TRIALS = 3  # per setting: the study shows which objects work; the floors are measured apart (README)


def random_indices(seed: int = RANDOM_SEED, n: int = 20) -> tuple[int, ...]:
    """The random_urdfs of the object study: n of pybullet_data's 1000, drawn by `seed` (RANDOM_INDICES)."""
    import numpy as np

    return tuple(sorted(int(i) for i in np.random.default_rng(seed).choice(1000, n, replace=False)))


def object_studies() -> tuple[Study, ...]:
    linear = tuple(
        Study("linear.yaml", f"objects/{name}-linear", (CONTROLLERS,), ("path.speed=0.2", *sets), OBJECT_TRIALS)
        for name, sets in OBJECT_SETS.items()
    )
    circular = Study(
        "circular.yaml",
        "objects/cuboid-circular",
        (CONTROLLERS,),
        ("path.speed=0.2", *OBJECT_SETS["cuboid"]),
        OBJECT_TRIALS,
    )
    grid = "object.index=" + ",".join(map(str, RANDOM_INDICES))
    randoms = Study("linear.yaml", "objects/random-linear", (grid, CONTROLLERS), ("path.speed=0.2", *RANDOM_SETS), 2)
    return (*linear, circular, randoms)


@dataclass(frozen=True)
class Study:
    """One evaluation: a spec, grid options, and the run folder under results/."""

    spec: str
    out: str
    grid: tuple[str, ...] = ()
    sets: tuple[str, ...] = field(default_factory=tuple)
    trials: int = 25


STUDIES = (
    Study("paper.yaml", "paper", (CONTROLLERS,)),
    Study("paper.yaml", "fetch-paper", (CONTROLLERS,), ("robot=fetch",)),
    Study("linear.yaml", "linear", (SPEEDS, "path.direction=-1,1", CONTROLLERS)),
    Study("linear-fast.yaml", "linear-fast", (FAST_SPEEDS, FAST_SIDES, CONTROLLERS)),
    Study("circular.yaml", "circular", (SPEEDS, CONTROLLERS)),
    Study("sinusoidal.yaml", "sinusoidal", (SPEEDS, CONTROLLERS)),
    Study("linear.yaml", "ablations/lambda", ("predictor.lam=0.9,0.98,1.0",), ("path.speed=0.3",)),
    Study("linear.yaml", "ablations/k", ("planner.k=1,4,16",), ("path.speed=0.3",)),
    Study("linear.yaml", "ablations/noise", ("observer.noise_std=0,0.002,0.005",), ("path.speed=0.3",)),
    Study("circular.yaml", "ablations/omega", ("predictor.omega=path,auto",), ("path.speed=0.2",)),  # path: ω given
    Study("paper.yaml", "compute-cost/paper", (COSTS, "path.speed=0.1,0.3"), COST_SETS),
    Study("linear.yaml", "compute-cost/dgrasp", (COSTS, "path.speed=0.1,0.3"), COST_SETS),
    Study("linear.yaml", "camera-linear", ("path.speed=0.1,0.3",), CAMERA),
    Study("circular.yaml", "camera-circular", (), CAMERA),
    Study("sinusoidal.yaml", "camera-sinusoidal", (), CAMERA),
    # Speeds that change: λ and memory_s with the detector off and on, per profile (the success-vs-λ figure), for the
    # intercept controller; the tracking controller fits its own short memory (controller.track.local_memory_s), so
    # only the detector is its grid ...
    *(
        Study(spec, f"forgetting/{name}/{kind}", grid, (*sets, *extra), SCREEN_TRIALS)
        for name, (spec, sets) in PROFILE_STUDIES.items()
        for kind, grid, extra in (
            ("lam", (LAMBDAS, DETECTOR), ("controller.type=intercept",)),
            ("memory", (MEMORIES, DETECTOR), ("controller.type=intercept",)),
            ("track", (DETECTOR,), ("controller.type=track",)),
        )
    ),
    # ... and Akinola et al.'s protocol: random belt poses, constant and vary-speed, at their 3 and 5 cm/s and beyond.
    Study("akinola.yaml", "akinola/task", ("path.speed=0.03,0.05", VARY, CONTROLLERS), (), SCREEN_TRIALS),
    Study("akinola.yaml", "akinola/beyond", ("path.speed=0.1,0.5", VARY, CONTROLLERS), (), SCREEN_TRIALS),
)
STUDIES += object_studies()

# The mobile base (issue 22): the paper's static test with a fixed base (80 trials, as its results80.csv), the base
# approaching a resting cube at 0.1 m/s (mobile.yaml) and 0.05 m/s, each against "drive, stop, then grasp"
# (base.wait), and the base driving beside the paper's 0.1 m/s belt the same way and the opposite way (against it, the
# object passes the arm at 0.2 m/s).
ROBOTS = "robot=panda,fetch"
WAIT = "base.wait=false,true"
SLOW_APPROACH = ("base.velocity=[0.05,0]", "base.start=[-0.175,0]", "base.stop_at=3.5")
BELT_SAME = ("base.velocity=[0,-0.1]", "base.start=[0,0.2]", "base.stop_at=5")
BELT_OPPOSITE = ("base.velocity=[0,0.1]", "base.start=[0,-0.2]", "base.stop_at=5")
STUDIES += (
    Study("static.yaml", "mobile/static", (CONTROLLERS,), (), 80),
    Study("mobile.yaml", "mobile/approach-0.1", (ROBOTS, WAIT, CONTROLLERS)),
    Study("mobile.yaml", "mobile/approach-0.05", (WAIT, CONTROLLERS), SLOW_APPROACH, 10),
    Study("paper.yaml", "mobile/belt-same", (ROBOTS, CONTROLLERS), BELT_SAME),
    Study("paper.yaml", "mobile/belt-opposite", (ROBOTS, CONTROLLERS), BELT_OPPOSITE),
)


FULL_TRIALS = 500  # per setting and controller: 500/500 has a Wilson 95 % lower bound of 0.992


def full_studies(trials: int = FULL_TRIALS) -> tuple[Study, ...]:
    """The headline settings, powered: the paper's geometry at 0.1 m/s with both robots, the belt at 0.5 m/s, the
    circle and the sinusoid at 0.3 m/s, and the paper's static test, each for every controller in
    dgrasp.registry (the built-in ones)."""
    from dgrasp import registry

    controllers = ("controller.type=" + ",".join(registry.BUILTIN["controller"]),)
    return (
        Study("paper.yaml", "full/paper", controllers, ("path.speed=0.1",), trials),
        Study("paper.yaml", "full/fetch-paper", controllers, ("robot=fetch", "path.speed=0.1"), trials),
        Study("linear.yaml", "full/linear-0.5", controllers, ("path.speed=0.5",), trials),
        Study("circular.yaml", "full/circular-0.3", controllers, ("path.speed=0.3",), trials),
        Study("sinusoidal.yaml", "full/sinusoidal-0.3", controllers, ("path.speed=0.3",), trials),
        Study("static.yaml", "full/static", controllers, (), trials),  # the paper's static test, to show >= 99 %
    )


SWEEPS = (("tpose", ()), ("tpose-fetch", ("robot=fetch",)))


@dataclass(frozen=True)
class Where:
    """Where the studies run and write: the results folder, worker processes, the backend and its scheduler."""

    results: Path = RESULTS
    workers: int | None = None
    backend: str = "local"
    scheduler: str | None = None


PLANE_SPEC, PLANE_SAMPLES = "akinola.yaml", 60  # the t_pose plane's lookup against executed moves


def run_plane_check(where: Where) -> None:
    """results/tpose-plane/lookup.csv: the plane's lookup vs executed moves at random (x, y, yaw)."""
    from dgrasp.files import atomic_write_csv
    from dgrasp.runs.folders import RunFolder
    from dgrasp.tpose import cache
    from dgrasp.tpose import plane as tpose_plane

    spec = load_spec(EXPERIMENTS / PLANE_SPEC)
    out = where.results / "tpose-plane"
    run = RunFolder(out, "tpose-plane", spec).start()
    plane = cache.plane(spec, workers=where.workers)
    frame = tpose_plane.lookup_check(spec, plane, PLANE_SAMPLES, workers=where.workers)
    atomic_write_csv(out / "lookup.csv", frame)
    run.finish("ok", samples=len(frame))
    print(f"\ntpose-plane: {tpose_plane.lookup_summary(frame)}", flush=True)


def run_sweep(out: str, sets: tuple[str, ...], where: Where) -> None:
    spec = load_spec(EXPERIMENTS / "tpose.yaml", sets)
    ys = sweep.y_values(81, 0.4, -0.4, spec)
    frame = sweep_to_folder(spec, ys, where.results / out, workers=where.workers)
    print(f"\n{out}: {sweep.summary_text(frame)}", flush=True)


def study_points(study: Study) -> list:
    return evaluate.grid_points(load_spec(EXPERIMENTS / study.spec, study.sets), study.grid)


def run_study(study: Study, where: Where) -> None:
    spec = load_spec(EXPERIMENTS / study.spec, study.sets)
    points = study_points(study)
    evaluate.check_feasible(points, where.workers)
    for warning in evaluate.convergence_warnings(points):
        print(f"{study.out}: {warning}", flush=True)
    out = where.results / study.out
    argv = ["dgrasp", "evaluate", str(EXPERIMENTS / study.spec), "--out", str(out), "--trials", str(study.trials)]
    argv += [a for g in study.grid for a in ("--grid", g)] + [a for s in study.sets for a in ("--set", s)]
    result = evaluate.run_to_folder(
        spec,
        points,
        out,
        study.trials,
        workers=where.workers,
        backend=where.backend,
        scheduler=where.scheduler,
        argv=argv,
        force=True,  # regenerate: start over
    )
    print(f"\n{study.out}:\n{evaluate.summary_text(result.summary)}", flush=True)


def run_media(results: Path, workers: int, objects: bool = True) -> None:
    """scene.png, the trial GIFs and (with `objects`) objects.png of the object study, on `workers` processes."""
    randoms = {f"random {i:03d}": (*RANDOM_SETS[:1], f"object.index={i}", RANDOM_SETS[2]) for i in RANDOM_INDICES}
    print(flush=True)
    for line in pictures.draw_pictures(results, workers, {**OBJECT_SETS, **randoms} if objects else None):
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dgrasp.reproduce", description=__doc__)
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    parser.add_argument("--media-only", action="store_true", help="only scene.png and the GIFs (and the README)")
    parser.add_argument("--full", action="store_true", help=f"the headline settings, {FULL_TRIALS} trials each")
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
    start = time.perf_counter()
    studies = full_studies(args.trials or FULL_TRIALS) if args.full else STUDIES
    if args.trials and not args.full:
        studies = tuple(dataclasses.replace(s, trials=args.trials) for s in studies)
    if args.only:
        wanted = args.only.split(",")
        unknown = [w for w in wanted if not any(_picked(s, w) for s in studies)]
        if unknown:
            parser.error(f"--only: no study {', '.join(unknown)}")
        studies = tuple(s for s in studies if any(_picked(s, w) for w in wanted))
    if args.costs:
        print(measured_costs(where.results))
        return 0
    if args.estimate:
        print(estimate(studies, args.workers or runner.default_workers()))
        return 0
    workers = args.workers or runner.default_workers()
    if args.media_only:
        run_media(where.results, workers, objects=False)
        try:
            run_figures(where.results, workers)
        except plots.NoResultsError as exc:
            print(f"{exc}; {where.results / 'README.md'} not written", flush=True)
        return 0
    for out, sets in () if args.full or args.only else SWEEPS:
        run_sweep(out, sets, where)
    if not (args.full or args.only):
        run_plane_check(where)
    for study in studies:
        run_study(study, where)
    if not (args.full or args.only):
        run_media(where.results, workers)
    run_figures(where.results, workers)
    print(f"reproduce: done in {time.perf_counter() - start:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
