"""A predictor that follows change (pure): the CUSUM detector's false alarms and delays by Monte Carlo, its
normalisation against the χ² law, the restart against a fresh fit, and forgetting by memory in seconds."""

import math

import numpy as np
import pytest

from dgrasp.predict.change import CusumDetector
from dgrasp.predict.configure import forgetting_factor, predictor_for
from dgrasp.predict.predictor import ESS_FULL, PathPredictor
from dgrasp.spec import ExperimentSpec, with_overrides

RATE, NOISE = 60.0, 0.002


def predictor(degree=(0, 1), detector=True, lam=1.0):
    return PathPredictor(
        degree=degree,
        omega=0.0,
        lam=lam,
        converge_tol=0.005,
        min_observations=10,
        horizon=1.5,
        converge_std=0.003,
        detector=CusumDetector(35.0, 2.0, warmup=10) if detector else None,
    )


def feed(p, seed, duration, v0=0.1, v1=None, t_change=None, degree_x_moves=False):
    """A belt along -y from y = 0.7 (and along +x too with degree_x_moves), 2 mm noise at 60 Hz; a step of the
    speed from v0 to v1 at t_change."""
    rng = np.random.default_rng(seed)
    for i in range(int(duration * RATE)):
        t = i / RATE
        s = v0 * t if t_change is None or t < t_change else v0 * t_change + v1 * (t - t_change)
        x = 0.6 + (0.5 * s if degree_x_moves else 0.0)
        p.update(t, x + rng.normal(0, NOISE), 0.7 - s + rng.normal(0, NOISE))
    return p


@pytest.mark.parametrize("degree", [(0, 1), 1])
def test_no_false_alarm_on_a_constant_belt(degree):
    """24 seeds x 10 s = 240 s of observation at 60 Hz: no alarm (the design's rate is far below 1 per 240 s)."""
    alarms = sum(len(feed(predictor(degree), seed, 10.0, degree_x_moves=degree == 1).detections) for seed in range(24))
    assert alarms == 0


def test_the_normalised_innovations_follow_their_chi_square_law():
    """Under no change z = Σ e²/Var(e) is χ² with 2 degrees of freedom: mean 2, and P(z > 2 ln 20) = 5 %."""
    zs = []
    for seed in range(20):
        rng = np.random.default_rng(seed)
        p = predictor()
        for i in range(300):
            t = i / RATE
            p.update(t, 0.6 + rng.normal(0, NOISE), 0.7 - 0.1 * t + rng.normal(0, NOISE))
            if p.fit_n > 30:
                zs.append(p.detector.last_z)
    zs = np.array(zs)
    assert abs(zs.mean() - 2.0) < 0.1
    assert abs(np.mean(zs > 2 * math.log(20)) - 0.05) < 0.01


@pytest.mark.parametrize(("v0", "v1"), [(0.1, 0.3), (0.3, 0.1), (0.1, 0.15)])
def test_a_step_is_detected_within_a_few_observations(v0, v1):
    """Every seed: one alarm, within 0.1 s of a ±0.2 m/s step (0.3 s for +0.05 m/s), its onset estimated within
    0.15 s of the truth (90 % within 0.05 s for ±0.2 m/s)."""
    limit = 0.1 if abs(v1 - v0) >= 0.2 else 0.3
    for seed in range(30):
        p = feed(predictor(), seed, 2.5, v0, v1, t_change=1.0)
        found = p.detections
        assert len(found) == 1, [d.t for d in found]
        assert 0.0 < found[0].t - 1.0 <= limit
        assert abs(found[0].onset - 1.0) <= 0.15


def test_after_an_alarm_the_fit_is_a_fresh_fit_from_the_onset():
    p = feed(predictor(), 3, 2.0, 0.1, 0.3, t_change=1.0)
    onset = p.detections[0].onset
    fresh = predictor(detector=False)
    for t, x, y in p._buffer:
        if t >= onset:
            fresh.update(t, x, y)
    assert p.fit_n == fresh.fit_n
    ts = np.linspace(2.0, 3.0, 5)
    assert np.allclose(p.predict(ts), fresh.predict(ts), atol=1e-12)
    assert p.converged() and p.settling is False


def test_without_a_detector_lambda_one_is_left_biased_by_the_old_speed():
    """The reason for the detector: 1 s after a 0.1 -> 0.3 m/s step, λ = 1 still predicts 1 s ahead centimetres
    off; the restarted fit is within a few millimetres."""
    truth = 0.7 - (0.1 * 1.0 + 0.3 * 2.0)
    for seed in range(5):
        old = feed(predictor(detector=False), seed, 2.0, 0.1, 0.3, t_change=1.0).predict(3.0)[0, 1]
        new = feed(predictor(), seed, 2.0, 0.1, 0.3, t_change=1.0).predict(3.0)[0, 1]
        assert abs(old - truth) > 0.05
        assert abs(new - truth) < 0.01


def test_memory_in_seconds_means_the_same_at_any_rate():
    for rate in (30.0, 60.0, 120.0):
        spec = with_overrides(ExperimentSpec(), [f"observer.rate_hz={rate}", "predictor.memory_s=1.5"])
        lam = forgetting_factor(spec)
        assert lam ** (rate * 1.5) == pytest.approx(math.exp(-1))  # the weight of data 1.5 s old is 1/e
        assert predictor_for(spec).lam == lam
    assert forgetting_factor(ExperimentSpec()) == 1.0
    assert forgetting_factor(with_overrides(ExperimentSpec(), ["predictor.lam=0.97"])) == 0.97


@pytest.mark.parametrize("lam", [0.9, 0.95, 0.99])
def test_the_effective_sample_size(lam):
    """n_eff = (Σw)²/Σw² with w = λ^(n−k), computed directly; it tends to (1 + λ)/(1 − λ)."""
    p = predictor(detector=False, lam=lam)
    feed(p, 0, 200 / RATE)
    w = lam ** np.arange(p.fit_n)
    assert p.effective_n() == pytest.approx(w.sum() ** 2 / (w**2).sum(), rel=1e-9)
    assert p.effective_n() == pytest.approx((1 + lam) / (1 - lam), rel=0.01 if lam < 0.99 else 0.3)


def test_forgetting_can_converge_once_its_memory_is_full():
    """λ = 0.9 at 60 Hz remembers ~0.17 s: its prediction's standard error 1.5 s ahead stays above 3 mm on a line
    moving in x and y, so the standard-error test alone never passed; with a full memory it converges."""
    for seed in range(5):
        p = predictor(degree=1, detector=False, lam=0.9)
        rng = np.random.default_rng(seed)
        converged_at = None
        for i in range(300):
            t = i / RATE
            p.update(t, 0.6 + 0.05 * t + rng.normal(0, NOISE), 0.7 - 0.1 * t + rng.normal(0, NOISE))
            if p.converged():
                converged_at = t
                break
        assert converged_at is not None
        assert float(np.max(p.uncertainty(p.last_t + np.linspace(0, 1.5, 20)))) > 0.003
        assert p.effective_n() >= ESS_FULL * 19
