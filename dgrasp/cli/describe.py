"""What `dgrasp validate` and `dgrasp evaluate --dry-run` print: the resolved spec with the values derived from it,
and the plan of a batch (settings, trials, folder, a rough wall-time estimate). Nothing here writes a file.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from dgrasp.motion import paths
from dgrasp.planning.trapezoid import gripper_close_time
from dgrasp.spec import ExperimentSpec, spec_to_yaml
from dgrasp.spec.path_section import ROBOT_BASE_XY

# A rough cost model of one trial, measured on this project's reference machine (one core per worker): a world
# and its solvers ~0.05 s, ~15x real time at 240 Hz for the physics and planning, camera frames by their pixels.
TRIAL_SETUP_S = 0.05
STEPS_PER_WALL_S = 3600.0  # physics steps per wall second (240 Hz at 15x real time)
TRIAL_SIM_S = 3.5  # typical sim time of a trial (s): from the first observation to the lift
FRAME_S_PER_PIXEL = 0.018 / (320 * 240)  # TinyRenderer wall time per pixel of a camera frame (s)
SWEEP_POINT_S = 0.35  # wall time per point of a t_pose sweep (s)


def derived(spec: ExperimentSpec) -> list[tuple[str, str]]:
    """(name, text) of the values a spec implies: t_gripper, the path's extent on the table, the run-up."""
    t_gripper = gripper_close_time(spec.gripper.max_opening, spec.object.size, spec.gripper.velocity)
    path = paths.from_spec(spec.path, base=ROBOT_BASE_XY[spec.robot])  # a posed belt at its ranges' midpoints
    ramp = spec.path.ramp
    t_end = min(spec.planner.horizon, spec.sim.max_sim_s)
    xy = path.position(np.arange(-ramp, t_end + 0.005, 0.01))
    (x0, x1), (y0, y1) = spec.scene.table_x, spec.scene.table_y
    on = (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)
    seen = xy[on] if on.any() else xy[:1]
    start, first = path.position(-ramp), path.position(0.0)
    steps = len(np.arange(0.0, spec.planner.horizon + spec.planner.dt / 2, spec.planner.dt))
    gripper = (
        f"{t_gripper:.3f} s = (gripper.max_opening {spec.gripper.max_opening:g} − object.size "
        f"{spec.object.size:g}) / gripper.velocity {spec.gripper.velocity:g}"
        if spec.object.shape == "cube"
        else f"(gripper.max_opening {spec.gripper.max_opening:g} − the width of the grasp synthesised for the "
        f"{spec.object.shape}) / gripper.velocity {spec.gripper.velocity:g}"
    )
    return [
        ("t_gripper", gripper),
        (
            "path extent on the table",
            f"x {seen[:, 0].min():+.3f} … {seen[:, 0].max():+.3f} m, y {seen[:, 1].min():+.3f} … "
            f"{seen[:, 1].max():+.3f} m (from the ramp's start to {t_end:g} s, the planner's horizon or the "
            "trial's budget)",
        ),
        (
            "run-up",
            f"{spec.path.speed * ramp / 2:.3f} m in {ramp:g} s from ({start[0]:+.3f}, {start[1]:+.3f}) to the "
            f"first observation at ({first[0]:+.3f}, {first[1]:+.3f}), then {spec.path.speed:g} m/s",
        ),
        (
            "planning timeline",
            f"{steps} points (planner.horizon {spec.planner.horizon:g} s / dt {spec.planner.dt:g} s)",
        ),
        (
            "observations",
            f"every {1 / spec.observer.rate_hz:.4f} s, one per "
            f"{spec.sim.rate_hz / spec.observer.rate_hz:.2f} physics steps",
        ),
    ]


def describe(spec: ExperimentSpec, source: str | Path, table: str) -> str:
    """The resolved spec as YAML, then its derived values and its t_pose table as YAML comments."""
    lines = [f"# {source}: valid", spec_to_yaml(spec).rstrip(), "# derived values"]
    lines += [f"#   {name}: {text}" for name, text in derived(spec)]
    lines.append(f"#   t_pose table: {table}")
    return "\n".join(lines)


def table_text(spec: ExperimentSpec) -> str:
    """Where the t_pose table of `spec` comes from, and whether it still has to be built."""
    from dgrasp.tpose.cache import cached_path

    if spec.planner.tpose_table != "auto":
        return f"{spec.planner.tpose_table} (checked)"
    path = cached_path(spec)
    return f"cached at {path}" if path.is_file() else f"not cached yet; the first run builds {path}"


def trial_wall_s(spec: ExperimentSpec) -> float:
    """A rough wall time of one trial on one core (s)."""
    sim_s = min(TRIAL_SIM_S, spec.sim.max_sim_s)
    wall = TRIAL_SETUP_S + sim_s * spec.sim.rate_hz / STEPS_PER_WALL_S
    if spec.observer.type == "camera":
        wall += sim_s * spec.observer.rate_hz * FRAME_S_PER_PIXEL * spec.observer.width * spec.observer.height
    return wall


def estimate_wall_s(points: Sequence, trials: int, done: int, workers: int, tables_to_build: int) -> float:
    """A rough wall time of a batch (s): its trials spread over the workers, plus any t_pose table to build."""
    per_trial = float(np.mean([trial_wall_s(p.spec) for p in points]))
    jobs = len(points) * trials - done
    build = tables_to_build * 141 * SWEEP_POINT_S / max(1, workers)
    return build + per_trial * math.ceil(jobs / max(1, min(workers, max(jobs, 1))))


def duration(seconds: float) -> str:
    if seconds < 10:
        return f"{seconds:.1f} s"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def dry_run_text(points: Sequence, trials: int, out_dir: Path, workers: int, kept: int, notes: Sequence[str]) -> str:
    """What `evaluate --dry-run` prints: every setting, the trial count, the folder and an estimated wall time."""
    from dgrasp.tpose.cache import check_tables, distinct_tables

    total = len(points) * trials
    to_build = len(check_tables([p.spec for p in points]))
    lines = [f"{len(points)} setting{'s' * (len(points) != 1)} × {trials} trials = {total} trials"]
    lines += [f"  {i}: {p.label()}  [{p.config_hash}]" for i, p in enumerate(points)]
    lines.append(f"output folder: {out_dir}" + (f" (resuming: {kept} of {total} trials are done)" if kept else ""))
    lines += [f"t_pose table: {table_text(spec)}" for spec in distinct_tables([p.spec for p in points])]
    wall = estimate_wall_s(points, trials, kept, workers, to_build)
    lines.append(f"estimated wall time: ~{duration(wall)} on {workers} workers (a rough model; the machine decides)")
    lines += [f"note: {n}" for n in notes]
    lines.append("dry run: nothing was written")
    return "\n".join(lines)
