"""Benchmark of dgrasp.predict: update cost, prediction error against horizon, ω-estimation error.

Run as ``python bench/bench_rls.py``; ``run()`` returns the same numbers as a list of dicts.
"""

from __future__ import annotations

import itertools
import math
import statistics
import time

import numpy as np

from dgrasp.predict import HybridRLS, PathPredictor, PathRLS, estimate_omega

RATE = 30.0  # Hz
SPEED = 0.1  # m/s
RADIUS = 0.15  # m
OMEGA = {"linear": 0.0, "circle_ccw": SPEED / RADIUS, "circle_cw": SPEED / RADIUS, "sinusoidal": 2 * math.pi * 0.25}
# each path's natural structure (PathPredictor keywords), and the paper's model: one pair per axis
NATURAL = {
    "linear": dict(degree=1),
    "circle_ccw": dict(degree=0, oscillation="circle"),
    "circle_cw": dict(degree=0, oscillation="circle"),
    "sinusoidal": dict(degree=(0, 1), oscillation="x"),
}
PAPER = {
    "linear": dict(degree=1),
    "circle_ccw": dict(degree=0),
    "circle_cw": dict(degree=0),
    "sinusoidal": dict(degree=1),
}
NOISES_MM = (0.0, 2.0, 5.0)
HORIZONS_S = (0.25, 0.5, 1.0, 2.0, 3.0)
OMEGA_DURATIONS_S = (1.0, 2.0, 3.0, 4.0)
SEEDS = 20


def path(kind: str, t) -> np.ndarray:
    """True positions (m), shape (N, 2), at times t (s)."""
    t = np.asarray(t, dtype=float)
    w = OMEGA[kind]
    if kind == "linear":
        return np.stack([np.full_like(t, 0.6), 0.4 - SPEED * t], axis=-1)
    if kind.startswith("circle"):
        a = (w if kind == "circle_ccw" else -w) * t
        return np.stack([0.6 + RADIUS * np.cos(a), RADIUS * np.sin(a)], axis=-1)
    return np.stack([0.6 + 0.08 * np.sin(w * t), 0.4 - SPEED * t], axis=-1)


def observations(kind: str, duration: float, noise_mm: float, seed: int):
    t = np.arange(round(duration * RATE)) / RATE
    xy = path(kind, t) + np.random.default_rng(seed).normal(0.0, noise_mm / 1000, (t.size, 2))
    return t, xy


def feed(pred, t, xy):
    for ti, (x, y) in zip(t, xy, strict=True):
        pred.update(ti, x, y)
    return pred


def median_us(fn, calls: int = 5000) -> float:
    """Median wall time of one call (µs), after a warm-up."""
    for _ in range(500):
        fn()
    samples = []
    for _ in range(calls):
        start = time.perf_counter_ns()
        fn()
        samples.append(time.perf_counter_ns() - start)
    return statistics.median(samples) / 1000


def timing_rows() -> list[dict]:
    clock = iter(range(10**9))
    rows = []
    rls = HybridRLS(1, 2.0)
    rows.append(
        dict(name="HybridRLS.update", what="degree 1 + pair", us=median_us(lambda: rls.update(next(clock), 0.5)))
    )
    for osc in ("both", "circle"):
        prls = PathRLS(1, 2.0, osc)
        rows.append(
            dict(name="PathRLS.update", what=osc, us=median_us(lambda p=prls: p.update(next(clock) / RATE, 0.5, 0.3)))
        )
        pred = PathPredictor(1, 2.0, osc)
        rows.append(
            dict(
                name="PathPredictor.update+converged",
                what=f"{osc}, known ω",
                us=median_us(lambda p=pred: (p.update(next(clock) / RATE, 0.5, 0.3), p.converged())),
            )
        )
    for kind, n_obs in itertools.product(("circle_ccw", "sinusoidal"), (30, 120, 300, 900)):
        t, xy = observations(kind, n_obs / RATE, 2.0, 0)
        kw = NATURAL[kind]
        samples = []
        for _ in range(7):
            start = time.perf_counter()
            estimate_omega(t, xy, kw["degree"], oscillation=kw["oscillation"])
            samples.append(time.perf_counter() - start)
        rows.append(dict(name="estimate_omega", what=f"{kw['oscillation']}, N={n_obs}", us=min(samples) * 1e6))
    for kind, duration in itertools.product(("linear", "circle_ccw", "sinusoidal"), (5.0, 10.0, 30.0)):
        t, xy = observations(kind, duration, 2.0, 0)
        pred = PathPredictor(omega="auto", **NATURAL[kind])
        steps = []
        for ti, (x, y) in zip(t, xy, strict=True):
            start = time.perf_counter()
            pred.update(ti, x, y)
            steps.append(time.perf_counter() - start)
        rows.append(
            dict(
                name="PathPredictor auto trial",
                what=f"{kind}, {duration:g} s",
                total_s=float(np.sum(steps)),
                max_step_ms=float(np.max(steps) * 1000),
            )
        )
    return rows


def error_rows() -> list[dict]:
    """ω known, 1 s observed: natural structure and the paper's model, error against horizon."""
    rows = []
    for (model, structures), kind, noise in itertools.product(
        (("natural", NATURAL), ("paper", PAPER)), OMEGA, NOISES_MM
    ):
        errors = []
        for seed in range(SEEDS):
            t, xy = observations(kind, 1.0, noise, seed)
            pred = feed(PathPredictor(omega=OMEGA[kind], **structures[kind]), t, xy)
            ts = t[-1] + np.array(HORIZONS_S)
            errors.append(np.linalg.norm(pred.predict(ts) - path(kind, ts), axis=1))
        errors = np.array(errors) * 1000
        for j, horizon in enumerate(HORIZONS_S):
            rows.append(
                dict(
                    name="prediction_error",
                    model=model,
                    path=kind,
                    noise_mm=noise,
                    horizon_s=horizon,
                    mean_mm=float(errors[:, j].mean()),
                    max_mm=float(errors[:, j].max()),
                )
            )
    return rows


def omega_rows() -> list[dict]:
    """estimate_omega with the natural structure against observation length."""
    rows = []
    for kind, duration, noise in itertools.product(
        ("circle_ccw", "circle_cw", "sinusoidal"), OMEGA_DURATIONS_S, NOISES_MM
    ):
        kw = NATURAL[kind]
        est = np.array(
            [
                estimate_omega(*observations(kind, duration, noise, seed), kw["degree"], oscillation=kw["oscillation"])
                for seed in range(SEEDS)
            ]
        )
        true = OMEGA[kind] * (-1 if kind == "circle_cw" else 1)
        rel = np.abs(est - true) / abs(true)
        rows.append(
            dict(
                name="omega_estimate",
                path=kind,
                observed_s=duration,
                noise_mm=noise,
                mean_rel_error=float(rel.mean()),
                max_rel_error=float(rel.max()),
                wrong_sign=int(np.sum(np.sign(est) != np.sign(true))),
            )
        )
    return rows


def auto_rows() -> list[dict]:
    """PathPredictor(omega="auto"), natural structure: 1 s-ahead error after 1-4 s, and at convergence."""
    rows = []
    for kind, noise in itertools.product(("linear", "circle_ccw", "sinusoidal"), (2.0, 5.0)):
        errors = {d: [] for d in OMEGA_DURATIONS_S}
        first, at_first = [], []
        for seed in range(SEEDS):
            t, xy = observations(kind, 8.0, noise, seed)
            pred, seen = PathPredictor(omega="auto", **NATURAL[kind]), None
            for i, (ti, (x, y)) in enumerate(zip(t, xy, strict=True)):
                pred.update(ti, x, y)
                if (i + 1) / RATE in errors:
                    errors[(i + 1) / RATE].append(np.linalg.norm(pred.predict(ti + 1)[0] - path(kind, [ti + 1])[0]))
                if seen is None and pred.converged():
                    seen = ti
                    at_first.append(np.linalg.norm(pred.predict(ti + 1)[0] - path(kind, [ti + 1])[0]))
            first.append(math.nan if seen is None else seen)
        rows.append(
            dict(
                name="auto_prediction",
                path=kind,
                noise_mm=noise,
                **{f"mean_mm_{d:g}s": float(np.mean(e) * 1000) for d, e in errors.items()},
                converged_median_s=float(np.nanmedian(first)),
                converged_max_s=float(np.nanmax(first)),
                never_converged=int(np.isnan(first).sum()),
                at_convergence_mean_mm=float(np.mean(at_first) * 1000),
                at_convergence_max_mm=float(np.max(at_first) * 1000),
            )
        )
    return rows


def run() -> list[dict]:
    """All benchmark results, one dict per measurement."""
    return timing_rows() + error_rows() + omega_rows() + auto_rows()


def main() -> None:
    rows = run()
    for r in rows:
        if "us" in r:
            print(f"{r['name']:32s} {r['what']:22s} {r['us']:10.1f} µs")
        elif "total_s" in r:
            print(f"{r['name']:32s} {r['what']:22s} total {r['total_s']:6.2f} s, max step {r['max_step_ms']:6.1f} ms")
    errors = {
        (r["model"], r["path"], r["noise_mm"], r["horizon_s"]): r for r in rows if r["name"] == "prediction_error"
    }
    for model in ("natural", "paper"):
        print(f"\nprediction error (mm), mean (max) over {SEEDS} seeds; ω known; 1 s observed; {model} model")
        print(f"{'path':11s} {'noise':>5s} " + " ".join(f"{h:>13g}s" for h in HORIZONS_S))
        for kind, noise in itertools.product(OMEGA, NOISES_MM):
            cells = [errors[model, kind, noise, h] for h in HORIZONS_S]
            print(f"{kind:11s} {noise:5g} " + " ".join(f"{c['mean_mm']:6.1f} ({c['max_mm']:5.1f})" for c in cells))
    print(f"\nω estimate, natural structure, {SEEDS} seeds: mean / max relative error, wrong signs")
    print(f"{'path':11s} {'obs s':>5s} {'noise':>5s} {'mean':>8s} {'max':>8s} {'sign':>4s}")
    for r in rows:
        if r["name"] == "omega_estimate":
            print(
                f"{r['path']:11s} {r['observed_s']:5g} {r['noise_mm']:5g} "
                f"{r['mean_rel_error']:8.4f} {r['max_rel_error']:8.4f} {r['wrong_sign']:4d}"
            )
    print(f"\nauto ω, natural structure, {SEEDS} seeds: 1 s-ahead mean error (mm) after 1-4 s; convergence")
    for r in rows:
        if r["name"] == "auto_prediction":
            after = " ".join(f"{r[f'mean_mm_{d:g}s']:6.1f}" for d in OMEGA_DURATIONS_S)
            print(
                f"{r['path']:11s} {r['noise_mm']:3g} mm  {after}   converged median {r['converged_median_s']:.2f} s "
                f"max {r['converged_max_s']:.2f} s never {r['never_converged']}; error then "
                f"{r['at_convergence_mean_mm']:.1f} ({r['at_convergence_max_mm']:.1f}) mm"
            )


if __name__ == "__main__":
    main()
