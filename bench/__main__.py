"""`make bench`: speed figures of dgrasp on this machine, beside the paper's where one exists; writes bench.csv.

Every ratio is measured within one run (the machine is shared; absolute numbers drift).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from dgrasp import runner
from dgrasp.evaluate import _trial_job
from dgrasp.predict import HybridRLS, PathPredictor
from dgrasp.spec import ExperimentSpec, load_spec
from dgrasp.trial import run_trial

ROOT = Path(__file__).resolve().parent.parent
TRIALS = 80  # per worker count; includes each pool's start-up (workers build their IK solvers once)


def row(metric: str, value: float, unit: str, paper: float | None = None, note: str = "") -> dict:
    return {"metric": metric, "value": value, "unit": unit, "paper": paper, "note": note}


def bench_world() -> list[dict]:
    from dgrasp.sim.world import World

    spec = ExperimentSpec()
    builds = []
    for _ in range(6):
        start = time.perf_counter()
        world = World(spec)
        builds.append(time.perf_counter() - start)
        world.close()
    with World(spec) as world:
        world.arm.reset(world.model.ready)
        n = 2400
        start = time.perf_counter()
        world.step(n)
        rate = n / (time.perf_counter() - start)
    return [
        row("world build, first", builds[0], "s", note="Panda, belt, cube in a new DIRECT client"),
        row("world build, median of the next 5", float(np.median(builds[1:])), "s"),
        row("world steps per second (arm, belt, cube)", rate, "steps/s", note=f"{rate / 240:.0f}x real time at 240 Hz"),
    ]


def bench_ik() -> list[dict]:
    from dgrasp.sim.ik import IKSolver
    from dgrasp.sim.robots import PANDA

    ik = IKSolver(PANDA)
    seed = np.asarray(PANDA.ready)
    times, errors = [], []
    for y in np.linspace(0.4, -0.4, 41):
        for z in (0.065, 0.25):
            result = ik.solve((0.6, y, z), -np.pi / 2, seed)
            times.append(result.wall_s)
            errors.append(result.position_error)
    ik.close()
    return [
        row("IK solve, median", float(np.median(times)), "s", 0.094, "verified by FK; both gripper yaws tried"),
        row("IK solve, p95", float(np.percentile(times, 95)), "s"),
        row("IK FK error, max", float(np.max(errors)), "m"),
    ]


def bench_rls() -> list[dict]:
    t = np.arange(0, 3, 1 / 60)
    fit = HybridRLS(1, 1.5)
    start = time.perf_counter()
    for ti in t:
        fit.update(ti, 0.4 - 0.1 * ti)
    per_update = (time.perf_counter() - start) / len(t)
    pred = PathPredictor(degree=(0, 1), omega=0.0, horizon=1.5, converge_std=0.003)
    start = time.perf_counter()
    for ti in t:
        pred.update(ti, 0.6, 0.4 - 0.1 * ti)
        pred.converged()
    per_predictor = (time.perf_counter() - start) / len(t)
    return [
        row("RLS update (4 features)", per_update * 1e6, "µs"),
        row("path predictor update + convergence test", per_predictor * 1e6, "µs"),
    ]


def bench_trials() -> list[dict]:
    spec = load_spec(ROOT / "experiments" / "linear.yaml")
    run_trial(spec, 0)  # builds the t_pose table and this process's resources
    start = time.perf_counter()
    results = [run_trial(spec, i) for i in range(8)]
    wall = (time.perf_counter() - start) / len(results)
    sim = float(np.mean([r.sim_s for r in results]))
    grasp = float(np.nanmean([r.grasp_time for r in results]))
    out = [
        row("trial wall time (linear 0.1 m/s)", wall, "s"),
        row("real-time factor (sim s per wall s)", sim / wall, "x"),
        row("grasp time (linear 0.1 m/s)", grasp, "s", 7.2),
    ]
    spec_json = spec.model_dump_json()
    rates = {}
    for workers in (1, 2):
        jobs = [runner.Job(str(i), _trial_job, (spec_json, i)) for i in range(TRIALS)]
        start = time.perf_counter()
        done = runner.run_jobs(jobs, workers=workers)
        rates[workers] = len(done) / (time.perf_counter() - start)
    out += [
        row("trials per second, 1 worker", rates[1], "trials/s"),
        row("trials per second, 2 workers", rates[2], "trials/s"),
        row("speedup, 2 workers vs 1", rates[2] / rates[1], "x"),
    ]
    return out


def bench_compute_charge() -> list[dict]:
    """The compute model against the wall time of the same trials: what planner.ik_call_s stands for here."""
    out = []
    for name, sets in (("paper geometry", ()), ("dgrasp's linear", ())):
        spec = load_spec(ROOT / "experiments" / ("paper.yaml" if name == "paper geometry" else "linear.yaml"), sets)
        run_trial(spec, 0)
        results = [run_trial(spec, i) for i in range(6)]
        charged = sum(r.compute_charged_s for r in results)
        wall = sum(r.compute_wall_s for r in results)
        solves = sum(r.ik_solves for r in results)
        out += [
            row(f"compute charged by the model ({name}, 6 trials)", charged, "s", note=f"{solves} IK solves"),
            row(
                f"compute wall time of the same work ({name})", wall, "s", note=f"model / measured {charged / wall:.2f}"
            ),
            row(
                f"wall time per charged IK solve ({name})",
                wall / max(solves, 1),
                "s",
                note=f"model charges {spec.planner.ik_call_s:g} s",
            ),
        ]
    return out


def bench_camera() -> list[dict]:
    from dgrasp.sim.camera import PRESETS, Camera, CameraPose
    from dgrasp.sim.world import World

    out = []
    with World(ExperimentSpec(), visual=True) as world:
        world.arm.reset(world.model.ready)
        for name, pose in (
            ("perception frame 320x240 (side)", PRESETS["side"]),
            (
                "render frame 480x360 (oblique)",
                CameraPose(**{**PRESETS["oblique"].__dict__, "width": 480, "height": 360}),
            ),
        ):
            camera = Camera(world.client, pose)
            camera.capture()
            start = time.perf_counter()
            for _ in range(10):
                camera.capture()
            out.append(row(name, (time.perf_counter() - start) / 10, "s"))
    return out


def main() -> int:
    rows = []
    for part in (bench_world, bench_ik, bench_rls, bench_compute_charge, bench_trials, bench_camera):
        rows += part()
        print(f"{part.__name__}: done", file=sys.stderr, flush=True)
    frame = pd.DataFrame(rows)
    frame.to_csv(ROOT / "bench.csv", index=False, lineterminator="\n")
    shown = frame.assign(
        value=[f"{v:.4g}" for v in frame["value"]], paper=[f"{p:g}" if pd.notna(p) else "" for p in frame["paper"]]
    )
    print(shown.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
