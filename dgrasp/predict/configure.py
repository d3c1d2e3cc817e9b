"""The predictor a spec asks for, and a check that its settings can converge at all (pure numpy)."""

from __future__ import annotations

import math

import numpy as np

from dgrasp.motion import paths
from dgrasp.predict.change import make_detector
from dgrasp.predict.predictor import PathPredictor
from dgrasp.predict.rls import PathRLS

CAMERA_NOISE = 0.001  # m: the camera observer's own error when observer.noise_std is 0 (measured ~1–2 mm)


def forgetting_factor(spec) -> float:
    """λ of the spec: predictor.lam, or exp(−1/(observer.rate_hz · predictor.memory_s)), or 1."""
    p = spec.predictor
    if p.memory_s is not None:
        return math.exp(-1.0 / (spec.observer.rate_hz * p.memory_s))
    return 1.0 if p.lam is None else p.lam


def predictor_for(spec) -> PathPredictor:
    """The spec's PathPredictor; `omega: path` gives it the path's true ω (an ablation: the robot is told)."""
    p = spec.predictor
    return PathPredictor(
        degree=p.degree,
        omega=paths.path_omega(spec.path) if p.omega == "path" else p.omega,
        oscillation=p.oscillation,
        lam=forgetting_factor(spec),
        delta=p.delta,
        converge_tol=p.converge_tol,
        min_observations=p.min_observations,
        horizon=p.horizon,
        converge_std=p.converge_std,
        detector=make_detector(spec),
    )


def _effective_omega(spec) -> float:
    """The ω (rad/s) the fit uses: the predictor's own, else the path's; signed by the direction on a circle."""
    p = spec.predictor
    omega = p.omega if isinstance(p.omega, float) else paths.path_omega(spec.path)
    if p.oscillation == "circle":
        omega = omega * getattr(spec.path, "direction", 1)
    return omega


def convergence_key(spec) -> str:
    """Everything convergence_warning(spec) depends on, as text: settings with equal keys get the same answer."""
    parts = (spec.predictor.model_dump_json(), spec.observer.model_dump_json(), spec.planner.horizon)
    return repr((*parts, _effective_omega(spec)))


def std_floor(spec) -> float:
    """The smallest prediction standard error (m) the convergence test can ever see for this spec: with exact
    noise variance, over the predictor's horizon, at the best moment within the planning horizon.

    P and S of the fit depend only on the observation times and features, not on the data, so the floor is
    computed on a noise-free run of the model at the observer's rate (ω: the given one, else the path's).
    """
    p, obs = spec.predictor, spec.observer
    noise = obs.noise_std if obs.type == "ground_truth" else max(obs.noise_std, CAMERA_NOISE)
    if noise == 0 or p.converge_std is None:
        return 0.0
    omega = _effective_omega(spec)
    lam = forgetting_factor(spec)
    fit = PathRLS(p.degree, omega, oscillation=p.oscillation, lam=lam, delta=p.delta)
    memory = np.inf if lam == 1 else 1 / (obs.rate_hz * (1 - lam))
    duration = min(spec.planner.horizon, max(3.0, 10 * memory))
    grid = np.linspace(0.0, p.horizon, 20)
    best = np.inf
    for i, t in enumerate(np.arange(0.0, duration, 1 / obs.rate_hz)):
        fit.update(t, 0.0, 0.0)
        if i >= p.min_observations and i % 5 == 0:
            phi = fit.features(t + grid)
            cov = fit.P @ fit.S @ fit.P
            spread = np.einsum("...ij,jk,...ik->...", phi, cov, phi)
            if fit.weight - float(np.trace(fit.P @ fit.S)) > 0:  # σ can be estimated
                best = min(best, noise * float(np.sqrt(np.max(spread))))
    return best


def convergence_warning(spec) -> str | None:
    """One line when the predictor's settings can never meet predictor.converge_std, naming the keys; else None.

    With forgetting (λ < 1) a full memory stands in for the standard-error test (PathPredictor.converged), so
    only λ = 1 can be warned about."""
    p, obs = spec.predictor, spec.observer
    if forgetting_factor(spec) < 1:
        return None
    floor = std_floor(spec)
    if p.converge_std is None or floor <= p.converge_std:
        return None
    return (
        f"warning: at observer.rate_hz={obs.rate_hz:g} and observer.noise_std={obs.noise_std:g} the prediction's "
        f"standard error over predictor.horizon={p.horizon:g} s is at best {floor * 1000:.1f} mm, so "
        f"predictor.converge_std={p.converge_std:g} is met only when the noise happens to look small: expect "
        "trials to end not_converged"
    )
