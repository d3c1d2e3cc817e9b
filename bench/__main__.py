"""`make bench`: how close dgrasp runs to the physics limit on this machine; prints a table and writes bench.csv.

The machine is shared and noisy, so every figure that matters is a ratio measured within this one run: the raw step
rate of the same scene (World.step batched: carrier, arm hold and stepSimulation, nothing else) is measured in
rounds between the trial batches it is compared with. `--profile [ground_truth|camera]` prints the top of a profile
of one trial instead; `--quick` runs fewer trials (the RSS row then says how many it measured).
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import os
import pstats
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from bench import jobs
from bench.bench_gym import bench_gym
from dgrasp import jobs as runner
from dgrasp.runs.batch import _trial_job
from dgrasp.spec import ExperimentSpec, load_spec
from dgrasp.trial.run import run_trial

ROOT = Path(__file__).resolve().parent.parent
LINEAR = ROOT / "experiments" / "linear.yaml"
CAMERA = ("observer.type=camera", "observer.noise_std=0", "observer.rate_hz=30")
MIB = 2**20


def row(metric: str, value: float, unit: str, note: str = "") -> dict:
    return {"metric": metric, "value": value, "unit": unit, "note": note}


def trial_steps(spec: ExperimentSpec, result) -> int:
    """Physics steps a trial took: from the start of the carrier's ramp to its end."""
    return round((result.sim_s + spec.path.ramp) * spec.sim.rate_hz)


def raw_rate(spec: ExperimentSpec, steps: int, trial: int) -> float:
    """Steps per second of the trial's scene stepped alone: the arm holding its pre-grasp pose, the belt running."""
    from dgrasp.trial.env import Env

    with Env(spec) as env:
        env.reset(trial)
        start = time.perf_counter()
        env.world.step(steps)
        return steps / (time.perf_counter() - start)


def physics_s() -> float:
    """Wall time the idle worlds of this process have spent in stepSimulation (s)."""
    from dgrasp.trial import env

    return sum(world.physics_s for worlds in env._idle.values() for world in worlds)


def bench_trials(name: str, spec: ExperimentSpec, rounds: int, per_round: int) -> tuple[list[dict], list]:
    """Trial throughput against the raw step rate of the same scene, measured in alternating rounds."""
    run_trial(spec, 0)  # this process's IK solver, t_pose table and world
    raw_s = trial_s = inside_s = 0.0
    raw_n = trial_n = 0
    results = []
    for r in range(rounds):
        raw = raw_rate(spec, 1200, 1000 + r)
        raw_n, raw_s = raw_n + 1200, raw_s + 1200 / raw
        before, start = physics_s(), time.perf_counter()
        batch = [run_trial(spec, 1 + r * per_round + i) for i in range(per_round)]
        trial_s += time.perf_counter() - start
        inside_s += physics_s() - before
        trial_n += sum(trial_steps(spec, b) for b in batch)
        results += batch
    raw, rate, inside = raw_n / raw_s, trial_n / trial_s, trial_n / inside_s
    rows = [
        row(f"{name}: raw steps/s of the same scene", raw, "steps/s", f"{raw / spec.sim.rate_hz:.0f}x real time"),
        row(f"{name}: trial steps/s", rate, "steps/s", f"{len(results)} trials, {trial_s / len(results):.3f} s each"),
        row(f"{name}: trial real-time factor", rate / spec.sim.rate_hz, "x", "sim s per wall s, ramp included"),
        row(f"{name}: fraction of the physics limit", rate / raw, "ratio", "trial steps/s / raw steps/s"),
        row(f"{name}: the trials' own stepSimulation", inside, "steps/s", f"{inside / raw:.2f} of the raw rate"),
        row(f"{name}: wall time in stepSimulation", rate / inside, "ratio", "of the trials' wall time"),
        row(f"{name}: success", float(np.mean([b.success for b in results])), "rate"),
    ]
    return rows, results


@contextlib.contextmanager
def frame_meter():
    """Wall time, count and renders of every camera frame taken inside the block (wraps CameraObserver)."""
    from dgrasp.trial import observers as observe

    meter = {"frames": 0, "wall": 0.0, "window": 0, "coarse": 0, "full": 0, "pixels": 0}
    observe_frame, stats = observe.CameraObserver.observe, observe.CameraObserver.stats

    def timed(self, world):
        start = time.perf_counter()
        try:
            return observe_frame(self, world)
        finally:
            meter["wall"] += time.perf_counter() - start
            meter["frames"] += 1

    def counted(self):
        for key, value in self.render_stats().items():
            meter[key] += value
        return stats(self)

    observe.CameraObserver.observe, observe.CameraObserver.stats = timed, counted
    try:
        yield meter
    finally:
        observe.CameraObserver.observe, observe.CameraObserver.stats = observe_frame, stats


def bench_camera_trials(rounds: int, per_round: int) -> list[dict]:
    spec = load_spec(LINEAR, CAMERA)
    with frame_meter() as meter:
        rows, results = bench_trials("camera 30 Hz", spec, rounds, per_round)
    renders = meter["window"] + meter["coarse"] + meter["full"]
    errors = [r.obs_error_mean for r in results]
    note = f"{meter['window']} windows, {meter['coarse']} coarse and {meter['full']} full views"
    return [
        *rows,
        row("camera 30 Hz: mean position error", float(np.nanmean(errors)) * 1000, "mm", "observed vs true (x, y)"),
        row("camera 30 Hz: ms per frame, in trials", meter["wall"] / meter["frames"] * 1000, "ms", "render + locate"),
        row("camera 30 Hz: renders per frame", renders / meter["frames"], "renders", note),
        row("camera 30 Hz: pixels per render", meter["pixels"] / renders, "px", "320 x 240 = 76800 in full"),
    ]


def bench_camera_frames(frames: int = 24) -> list[dict]:
    """One perception frame before (the World's own client with the full meshes, the whole 320 x 240 image) and
    after (the perception copy, a window about the cube), on the same scenes: the arm at its pre-grasp pose, the
    cube at points along the belt."""
    from dgrasp.sim.camera import PRESETS, Camera
    from dgrasp.sim.world import World

    out = {}
    with World(ExperimentSpec(), visual=True) as world:
        world.carrier.update = lambda t: None
        world.arm.reset(world.model.ready)
        surfaces, scene = (world.table, world.carrier.body), world.perception()
        cameras = {"before": Camera(world.client, PRESETS["side"]), "after": Camera(scene.client, PRESETS["side"])}
        for kind, camera in cameras.items():
            wall, errors, pixels = 0.0, [], 0
            for y in np.linspace(-0.35, 0.35, frames):
                world.client.resetBasePositionAndOrientation(world.object, [0.6, y, 0.065], [0, 0, 0, 1])
                truth = world.object_state().position
                start = time.perf_counter()
                window = None
                if kind == "after":  # as a trial's frames: the copy synced, a window about a near prediction
                    world.perception()
                    window = camera.window_around(truth + np.array([0.004, -0.006, 0.0]), 0.87 * 0.05 + 0.02)
                    scene.cull(camera, window)
                frame = camera.capture(rgb=False, window=window)
                seen = camera.locate(frame, world.object, 0.05, surfaces)
                wall += time.perf_counter() - start
                pixels += frame.depth.size
                if seen.position is not None:
                    errors.append(np.hypot(*(seen.position[:2] - truth[:2])))
            out[kind] = (wall / frames * 1000, pixels / frames, float(np.mean(errors)) * 1000, len(errors))
    return [
        row(f"camera frame {kind}: ms per frame", ms, "ms", f"{px:.0f} px, mean error {err:.2f} mm over {n} seen")
        for kind, (ms, px, err, n) in out.items()
    ]


def bench_workers(per_worker: int, rounds: int = 8) -> list[dict]:
    """Trials per second on 1 and 2 worker processes, in alternating rounds (the machine's load drifts: measured
    one after the other, the ratio moved between 1.81 and 1.96 on the same code; in 3 rounds of 30 trials a worker
    the rounds' ratios once ranged from 1.11 to 2.48 while a neighbour's load came and went). The median of the
    rounds' ratios is printed beside the ratio of the totals: a burst of load in either half of a round spoils that
    round alone."""
    spec_json = load_spec(LINEAR).model_dump_json()
    done, wall = {1: 0, 2: 0}, {1: 0.0, 2: 0.0}
    ratios = []
    share = max(1, per_worker // rounds)
    for r in range(rounds):
        rate = {}
        for workers in (1, 2):
            first = (r * 3 + workers) * 1000
            jobs_ = [runner.Job(str(i), _trial_job, (spec_json, first + i)) for i in range(share * workers)]
            start = time.perf_counter()
            n = len(runner.run_jobs(jobs_, workers=workers))
            seconds = time.perf_counter() - start
            done[workers], wall[workers] = done[workers] + n, wall[workers] + seconds
            rate[workers] = n / seconds
        ratios.append(rate[2] / rate[1])
    rates = {w: done[w] / wall[w] for w in (1, 2)}
    note = f"{rounds} alternating rounds of {share} trials per worker, pool start-up included"
    spread = f"rounds: {', '.join(f'{x:.2f}' for x in ratios)}"
    return [
        row("trials/s, 1 worker", rates[1], "trials/s", note),
        row("trials/s, 2 workers", rates[2], "trials/s", note),
        row("speed-up, 2 workers vs 1", rates[2] / rates[1], "x", spread),
        row("speed-up, median of the rounds", float(np.median(ratios)), "x", f"{rounds} rounds"),
    ]


def bench_batch_shape(n: int, rounds: int = 3) -> list[dict]:
    """Seconds of a batch of n settings × 1 trial against n trials of 1 setting, with a stand-in trial job (no
    simulation: the batch's own bookkeeping, the journal and the tables it keeps current, is all there is), in
    alternating rounds; each in its own fresh run folder, the checks before it (plan) not timed."""
    import tempfile
    from unittest import mock

    from dgrasp.runs import batch

    spec = load_spec(ROOT / "experiments" / "smoke.yaml")
    speeds = ",".join(f"{0.05 + 0.25 * i / n:.6f}" for i in range(n))
    shapes = {"wide": ([f"path.speed={speeds}"], 1), "deep": ([], n)}
    seconds = {name: [] for name in shapes}
    with tempfile.TemporaryDirectory() as tmp, mock.patch.object(batch, "_trial_job", jobs.stand_in_trial):
        for r in range(rounds):
            for name, (grid, trials) in shapes.items():
                points = batch.grid_points(spec, grid)
                opts = batch.BatchOptions(trials, workers=2)
                planned = batch.Batch(spec, tuple(points), Path(tmp) / f"{name}{r}", opts, None)
                start = time.perf_counter()
                with open(os.devnull, "w") as quiet, contextlib.redirect_stderr(quiet):
                    batch.run(planned)
                seconds[name].append(time.perf_counter() - start)
    wide, deep = (float(np.median(seconds[k])) for k in ("wide", "deep"))
    note = f"median of {rounds} alternating rounds, stand-in trials on 2 workers"
    return [
        row(f"batch of {n} settings x 1 trial", wide, "s", note),
        row(f"batch of 1 setting x {n} trials", deep, "s", note),
        row("wide batch vs deep batch", wide / deep, "x", "bookkeeping alone: the floor is within 1.2"),
    ]


def bench_rss(per_worker: int, workers: int = 2) -> list[dict]:
    """Each worker's RSS after its first trial and after its last, over `per_worker` trials each."""
    spec_json = load_spec(LINEAR).model_dump_json()
    todo = [runner.Job(str(i), jobs.trial_rss, (spec_json, i)) for i in range(per_worker * workers)]
    by_pid: dict[int, list[int]] = {}
    for result in runner.run_jobs(todo, workers=workers):
        pid, rss, _ = result.value
        by_pid.setdefault(pid, []).append(rss)
    out = []
    for k, (pid, rss) in enumerate(sorted(by_pid.items())):
        note = f"pid {pid}: {len(rss)} trials, peak {max(rss) / MIB:.1f} MiB"
        out.append(row(f"RSS worker {k + 1}, after its first trial", rss[0] / MIB, "MiB", note))
        out.append(row(f"RSS worker {k + 1}, after its last trial", rss[-1] / MIB, "MiB", f"{len(rss)} trials"))
        out.append(row(f"RSS worker {k + 1}, growth", (rss[-1] - rss[0]) / MIB, "MiB", f"over {len(rss)} trials"))
    return out


def bench_ik() -> list[dict]:
    from dgrasp.sim.ik import IKSolver
    from dgrasp.sim.robots import PANDA

    ik = IKSolver(PANDA)
    seed = np.asarray(PANDA.ready)
    times = [ik.solve((0.6, y, z), -np.pi / 2, seed).wall_s for y in np.linspace(0.4, -0.4, 41) for z in (0.065, 0.25)]
    ik.close()
    return [row("IK solve, median", float(np.median(times)), "s", "verified by FK; paper: 0.094 s (TRAC-IK)")]


def profile(kind: str, top: int = 25) -> None:
    """Print the top entries (own time, then cumulative) of a cProfile of one warm trial."""
    spec = load_spec(LINEAR, CAMERA if kind == "camera" else ())
    run_trial(spec, 0)
    profiler = cProfile.Profile()
    profiler.enable()
    run_trial(spec, 1)
    profiler.disable()
    for order in ("tottime", "cumulative"):
        pstats.Stats(profiler, stream=sys.stdout).strip_dirs().sort_stats(order).print_stats(top)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench", description=__doc__)
    parser.add_argument("--profile", nargs="?", const="ground_truth", choices=("ground_truth", "camera"))
    parser.add_argument("--quick", action="store_true", help="fewer trials (RSS over 200 trials per worker)")
    parser.add_argument("--gym", action="store_true", help="only the Gymnasium environment's rows")
    parser.add_argument("--rss-trials", type=int, default=None, help="trials per worker for the RSS rows")
    args = parser.parse_args(argv)
    if args.profile:
        profile(args.profile)
        return 0
    quick = args.quick
    parts = [
        lambda: bench_trials("ground truth", load_spec(LINEAR), 3, 6 if quick else 12)[0],
        lambda: bench_camera_trials(2, 3 if quick else 6),
        bench_camera_frames,
        bench_ik,
        lambda: bench_workers(32 if quick else 96),
        lambda: bench_rss(args.rss_trials or (200 if quick else 2000)),
        lambda: bench_gym(3, 2 if quick else 4),
        lambda: bench_batch_shape(300 if quick else 1000),
    ]
    if args.gym:
        parts = parts[-1:]
    rows = []
    for part in parts:
        rows += part()
        print(f"{rows[-1]['metric']}: done", file=sys.stderr, flush=True)
    frame = pd.DataFrame(rows)
    frame.to_csv(ROOT / "bench.csv", index=False, lineterminator="\n")
    print(frame.assign(value=[f"{v:.4g}" for v in frame["value"]]).to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
