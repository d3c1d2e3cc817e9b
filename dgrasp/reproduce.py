"""`make reproduce`: regenerate results/ from experiments/ — the t_pose sweep, the evaluations, the figures and
results/README.md. Every study here is an ordinary run folder, the same as the CLI would write.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from dgrasp import evaluate, plots, render, report, sweep
from dgrasp.spec import load_spec

EXPERIMENTS = Path("experiments")
RESULTS = Path("results")
SPEEDS = "path.speed=0.05,0.1,0.2,0.3,0.5"
CAMERA = ("observer.type=camera", "observer.noise_std=0", "observer.rate_hz=30")
# How slow may planning be? Per-solve IK cost from dgrasp's measured 0.5 ms to the paper's TRAC-IK mean of 94 ms; the
# IK budget per candidate is raised to 2 s so that only the charged time, not the timeout, decides.
COSTS = "planner.ik_call_s=0.0005,0.002,0.01,0.094"
COST_SETS = ("planner.ik_timeout=2",)
# Every study of changing speeds runs each controller listed here: add ",track" once the tracking controller lands.
CONTROLLERS = "controller.type=intercept"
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


@dataclass(frozen=True)
class Study:
    """One evaluation: a spec, grid options, and the run folder under results/."""

    spec: str
    out: str
    grid: tuple[str, ...] = ()
    sets: tuple[str, ...] = field(default_factory=tuple)
    trials: int = 25


STUDIES = (
    Study("paper.yaml", "paper"),
    Study("paper.yaml", "fetch-paper", (), ("robot=fetch",)),
    Study("linear.yaml", "linear", (SPEEDS, "path.direction=-1,1")),
    Study("circular.yaml", "circular", (SPEEDS,)),
    Study("sinusoidal.yaml", "sinusoidal", (SPEEDS,)),
    Study("linear.yaml", "ablations/lambda", ("predictor.lam=0.9,0.98,1.0",), ("path.speed=0.3",)),
    Study("linear.yaml", "ablations/k", ("planner.k=1,4,16",), ("path.speed=0.3",)),
    Study("linear.yaml", "ablations/noise", ("observer.noise_std=0,0.002,0.005",), ("path.speed=0.3",)),
    Study("circular.yaml", "ablations/omega", ("predictor.omega=path,auto",), ("path.speed=0.2",)),  # path: ω given
    Study("paper.yaml", "compute-cost/paper", (COSTS, "path.speed=0.1,0.3"), COST_SETS),
    Study("linear.yaml", "compute-cost/dgrasp", (COSTS, "path.speed=0.1,0.3"), COST_SETS),
    Study("linear.yaml", "camera-linear", ("path.speed=0.1,0.3",), CAMERA),
    Study("circular.yaml", "camera-circular", (), CAMERA),
    Study("sinusoidal.yaml", "camera-sinusoidal", (), CAMERA),
    # Speeds that change: λ and memory_s with the detector off and on, per profile (the success-vs-λ figure) ...
    *(
        Study(spec, f"forgetting/{name}/{kind}", (grid, DETECTOR, CONTROLLERS), sets)
        for name, (spec, sets) in PROFILE_STUDIES.items()
        for kind, grid in (("lam", LAMBDAS), ("memory", MEMORIES))
    ),
    # ... Akinola et al.'s vary-speed profile on the linear belt at 0.1 and 0.3 m/s ...
    Study("segments.yaml", "profiles/segments", ("path.speed=0.1,0.3", DETECTOR, CONTROLLERS)),
    # ... and their protocol: random belt poses, constant and vary-speed, at their 3 and 5 cm/s and beyond.
    Study("akinola.yaml", "akinola/task", ("path.speed=0.03,0.05", VARY, CONTROLLERS)),
    Study("akinola.yaml", "akinola/beyond", ("path.speed=0.1,0.2,0.3,0.5", VARY, CONTROLLERS)),
)


SWEEPS = (("tpose", ()), ("tpose-fetch", ("robot=fetch",)))


PLANE_SPEC, PLANE_SAMPLES = "akinola.yaml", 150  # the t_pose plane's lookup against executed moves


def run_plane_check(workers: int | None) -> None:
    """results/tpose-plane/lookup.csv: the plane's lookup vs executed moves at random (x, y, yaw)."""
    from dgrasp import tpose_plane
    from dgrasp.results import RunFolder

    spec = load_spec(EXPERIMENTS / PLANE_SPEC)
    out = RESULTS / "tpose-plane"
    run = RunFolder(out, "tpose-plane", spec).start()
    plane = tpose_plane.tpose_plane(spec, workers=workers)
    frame = tpose_plane.lookup_check(spec, plane, PLANE_SAMPLES, workers=workers)
    tpose_plane.write_check(frame, out)
    run.finish("ok", samples=len(frame))
    print(f"\ntpose-plane: {tpose_plane.lookup_summary(frame)}", flush=True)


def run_sweep(out: str, sets: tuple[str, ...], workers: int | None) -> None:
    spec = load_spec(EXPERIMENTS / "tpose.yaml", sets)
    ys = sweep.y_values(81, 0.4, -0.4, spec)
    frame = sweep.run_to_folder(spec, ys, RESULTS / out, workers=workers)
    print(f"\n{out}: {sweep.summary_text(frame)}", flush=True)


def run_study(study: Study, workers: int | None) -> None:
    spec = load_spec(EXPERIMENTS / study.spec, study.sets)
    points = evaluate.grid_points(spec, study.grid)
    evaluate.check_feasible(points, workers)
    for warning in evaluate.convergence_warnings(points):
        print(f"{study.out}: {warning}", flush=True)
    argv = ["dgrasp", "evaluate", str(EXPERIMENTS / study.spec), "--out", str(RESULTS / study.out)]
    argv += [a for g in study.grid for a in ("--grid", g)] + [a for s in study.sets for a in ("--set", s)]
    result = evaluate.run_to_folder(spec, points, RESULTS / study.out, study.trials, workers=workers, argv=argv)
    print(f"\n{study.out}:\n{evaluate.summary_text(result.summary)}", flush=True)


# One animation per path type (trial 0, the evaluation's seed) and the picture of the setup, in results/figures/.
ANIMATIONS = ("linear.yaml", "circular.yaml", "sinusoidal.yaml")
ANIMATION_SIZE, ANIMATION_FPS = (480, 360), 15.0  # ~0.15 MB a GIF (the limit for the repository is 3 MB)
SCENE_SPEC = "linear.yaml"


def run_media() -> None:
    """results/figures/scene.png and trial_<path>.gif (both deterministic: the same bytes on a rerun)."""
    figures = RESULTS / "figures"
    scene = render.write_scene(load_spec(EXPERIMENTS / SCENE_SPEC), figures / "scene.png")
    print(f"\n{scene} written", flush=True)
    for name in ANIMATIONS:
        spec = load_spec(EXPERIMENTS / name)
        width, height = ANIMATION_SIZE
        out = figures / f"trial_{spec.path.type}.gif"
        info = render.render_trial(spec, 0, out, fps=ANIMATION_FPS, width=width, height=height)
        print(render.summary_text(info), flush=True)


def run_figures() -> None:
    """The figures (`dgrasp plot results`), then results/README.md exactly as `dgrasp report results` writes it."""
    figures = RESULTS / "figures"
    written = plots.plot_all(plots.find_sources([RESULTS]), figures)
    report.build_readme([RESULTS], RESULTS / "README.md", figures)
    print(f"\n{len(written)} figure files in {figures}; {RESULTS / 'README.md'} written", flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dgrasp.reproduce", description=__doc__)
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    parser.add_argument("--media-only", action="store_true", help="only scene.png and the GIFs (and the README)")
    parser.add_argument("--only", metavar="PREFIX", help="only the studies whose folder starts with PREFIX (no sweep)")
    parser.add_argument("--trials", type=int, default=None, help="trials per setting instead of each study's")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    if args.only:
        for study in STUDIES:
            if study.out.startswith(args.only):
                run_study(replace(study, trials=args.trials or study.trials), args.workers)
        return 0
    if args.media_only:
        run_media()
        try:
            run_figures()
        except plots.NoResultsError as exc:
            print(f"{exc}; {RESULTS / 'README.md'} not written", flush=True)
        return 0
    for out, sets in SWEEPS:
        run_sweep(out, sets, args.workers)
    run_plane_check(args.workers)
    for study in STUDIES:
        run_study(study, args.workers)
    run_media()
    run_figures()
    print(f"reproduce: done in {time.perf_counter() - start:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
