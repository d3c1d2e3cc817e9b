"""The pictures of `make reproduce` in results/figures/: scene.png, one animated trial per path type and objects.png,
drawn on worker processes. Each is deterministic: the same bytes on a rerun, on any number of workers."""

from __future__ import annotations

import multiprocessing
import traceback
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

from dgrasp import render
from dgrasp.report import plots
from dgrasp.spec import load_spec

EXPERIMENTS = Path("experiments")
# One animation per path type (trial 0, the evaluation's seed) and the picture of the setup.
ANIMATIONS = ("linear.yaml", "circular.yaml", "sinusoidal.yaml")  # the shortest first
ANIMATION_SIZE, ANIMATION_FPS = (480, 360), 15.0  # ~0.15 MB a GIF (the limit for the repository is 3 MB)
SCENE_SPEC = "linear.yaml"


def draw_scene(figures: Path) -> str:
    """figures/scene.png: the setup of SCENE_SPEC from the oblique camera."""
    return f"{render.write_scene(load_spec(EXPERIMENTS / SCENE_SPEC), figures / 'scene.png')} written"


def draw_animation(figures: Path, name: str, progress: bool = True) -> str:
    """figures/trial_<path type>.gif: trial 0 of the spec `name` (a progress bar on a terminal with `progress`)."""
    spec = load_spec(EXPERIMENTS / name)
    width, height = ANIMATION_SIZE
    out = figures / f"trial_{spec.path.type}.gif"
    info = render.render_trial(spec, 0, out, fps=ANIMATION_FPS, width=width, height=height, progress=progress)
    return render.summary_text(info)


def draw_objects(figures: Path, named: dict[str, tuple[str, ...]]) -> str:
    """figures/objects.png: every object of `named` (name: its --set options on linear.yaml) from above, with its
    grasp."""
    from dgrasp.planning.grasp import convex_hull_2d
    from dgrasp.render.object_grasps import plot_object_grasps
    from dgrasp.sim.objects import object_grasp, rest_vertices

    items = []
    for name, sets in named.items():
        spec = load_spec(EXPERIMENTS / "linear.yaml", sets)
        items.append((name, convex_hull_2d(rest_vertices(spec.object)), object_grasp(spec)))
    fig = plot_object_grasps(items, load_spec(EXPERIMENTS / "linear.yaml").gripper.max_opening)
    return f"{plots.save_figure(fig, figures / 'objects')[0]} written"


def draw_pictures(results: Path, workers: int, objects: dict[str, tuple[str, ...]] | None = None) -> list[str]:
    """Draw the pictures into results/figures on `workers` forked processes (objects.png only when `objects` names
    them); returns each one's summary line: the scene, the GIFs, then objects.png."""
    figures = results / "figures"
    jobs = [
        partial(draw_scene, figures),
        *(partial(draw_animation, figures, name, workers <= 1) for name in ANIMATIONS),
    ]
    jobs += [partial(draw_objects, figures, objects)] if objects else []
    if workers <= 1:
        return [job() for job in jobs]
    longest_first = [*jobs[:0:-1], jobs[0]]  # objects.png, the GIFs from the longest, the scene: they share workers
    with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=multiprocessing.get_context("fork")) as pool:
        lines = dict(zip(map(id, longest_first), pool.map(_call, longest_first), strict=True))
    return [lines[id(job)] for job in jobs]


def _call(job) -> str:
    """Run a picture job in a worker; its error comes back as the traceback's text (an exception that cannot be
    pickled back would otherwise surface as a broken pool)."""
    try:
        return job()
    except Exception:
        raise RuntimeError(traceback.format_exc()) from None
