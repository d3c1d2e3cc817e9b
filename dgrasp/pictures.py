"""The pictures of `make reproduce` in results/figures/: scene.png, one animated trial per path type and objects.png,
drawn on worker processes. Each is deterministic: the same bytes on a rerun, on any number of workers."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

from dgrasp import plots, render
from dgrasp.spec import load_spec

EXPERIMENTS = Path("experiments")
# One animation per path type (trial 0, the evaluation's seed) and the picture of the setup.
ANIMATIONS = ("circular.yaml", "sinusoidal.yaml", "linear.yaml")  # longest first: they share the workers
ANIMATION_SIZE, ANIMATION_FPS = (480, 360), 15.0  # ~0.15 MB a GIF (the limit for the repository is 3 MB)
SCENE_SPEC = "linear.yaml"


def draw_scene(figures: Path) -> str:
    """figures/scene.png: the setup of SCENE_SPEC from the oblique camera."""
    return f"{render.write_scene(load_spec(EXPERIMENTS / SCENE_SPEC), figures / 'scene.png')} written"


def draw_animation(figures: Path, name: str) -> str:
    """figures/trial_<path type>.gif: trial 0 of the spec `name`."""
    spec = load_spec(EXPERIMENTS / name)
    width, height = ANIMATION_SIZE
    out = figures / f"trial_{spec.path.type}.gif"
    return render.summary_text(render.render_trial(spec, 0, out, fps=ANIMATION_FPS, width=width, height=height))


def draw_objects(figures: Path, named: dict[str, tuple[str, ...]]) -> str:
    """figures/objects.png: every object of `named` (name: its --set options on linear.yaml) from above, with its
    grasp."""
    from dgrasp.figures.objects import plot_object_grasps
    from dgrasp.grasp import convex_hull_2d
    from dgrasp.sim.objects import object_grasp, rest_vertices

    items = []
    for name, sets in named.items():
        spec = load_spec(EXPERIMENTS / "linear.yaml", sets)
        items.append((name, convex_hull_2d(rest_vertices(spec.object)), object_grasp(spec)))
    fig = plot_object_grasps(items, load_spec(EXPERIMENTS / "linear.yaml").gripper.max_opening)
    return f"{plots.save_figure(fig, figures / 'objects')[0]} written"


def draw_pictures(results: Path, workers: int, objects: dict[str, tuple[str, ...]] | None = None) -> list[str]:
    """Draw the pictures into results/figures on `workers` forked processes (objects.png only when `objects` names
    them); returns each one's summary line, in a fixed order."""
    figures = results / "figures"
    jobs = [partial(draw_objects, figures, objects)] if objects else []
    jobs += [*(partial(draw_animation, figures, name) for name in ANIMATIONS), partial(draw_scene, figures)]
    if workers <= 1:
        return [job() for job in jobs]
    with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=multiprocessing.get_context("fork")) as pool:
        return list(pool.map(_call, jobs))


def _call(job) -> str:
    return job()
