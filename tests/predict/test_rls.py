import math

import numpy as np
import pytest

from dgrasp.predict import RLS, HybridRLS, PathPredictor, PathRLS, estimate_omega

RATE = 30.0  # Hz
SPEED = 0.1  # m/s
RADIUS = 0.15  # m
OMEGA_CIRCLE = SPEED / RADIUS  # rad/s
OMEGA_SINE = 2 * math.pi * 0.25  # rad/s
MODELS = {"linear": (1, 0.0), "circular": (0, OMEGA_CIRCLE), "sinusoidal": (1, OMEGA_SINE)}  # the paper's, per axis
# each path's natural structure: PathPredictor keyword arguments with ω known (a magnitude)
NATURAL = {
    "linear": dict(degree=1, omega=0.0),
    "circular": dict(degree=0, omega=OMEGA_CIRCLE, oscillation="circle"),
    "sinusoidal": dict(degree=(0, 1), omega=OMEGA_SINE, oscillation="x"),
}


def path(kind: str, t, direction: int = 1) -> np.ndarray:
    """True positions (m), shape (N, 2), of the three test paths at times t (s); direction -1: clockwise circle."""
    t = np.asarray(t, dtype=float)
    if kind == "linear":
        return np.stack([np.full_like(t, 0.6), 0.4 - SPEED * t], axis=-1)
    if kind == "circular":
        angle = direction * OMEGA_CIRCLE * t
        return np.stack([0.6 + RADIUS * np.cos(angle), RADIUS * np.sin(angle)], axis=-1)
    return np.stack([0.6 + 0.08 * np.sin(OMEGA_SINE * t), 0.4 - SPEED * t], axis=-1)


def obs_times(duration: float) -> np.ndarray:
    return np.arange(round(duration * RATE)) / RATE


def noisy(kind, t, seed, noise=0.002, direction=1) -> np.ndarray:
    return path(kind, t, direction) + np.random.default_rng(seed).normal(0.0, noise, (t.size, 2))


def fit(models, t, xy) -> list[HybridRLS]:
    fitters = [HybridRLS(*m) for m in models]
    for ti, row in zip(t, xy, strict=True):
        for f, v in zip(fitters, row, strict=True):
            f.update(ti, v)
    return fitters


def ahead_errors(kind, models, duration=1.0, ahead=1.0, noise=0.002, seeds=20) -> np.ndarray:
    """Euclidean error (m) `ahead` s after the last observation of one HybridRLS per axis, one per seed."""
    t = obs_times(duration)
    t_future = t[-1] + ahead
    truth = path(kind, [t_future])[0]
    errors = []
    for seed in range(seeds):
        predicted = [f.predict(t_future) for f in fit(models, t, noisy(kind, t, seed, noise))]
        errors.append(np.hypot(*(np.array(predicted) - truth)))
    return np.array(errors)


def feed(pred, kind, t, xy=None):
    xy = path(kind, t) if xy is None else xy
    for ti, (x, y) in zip(t, xy, strict=True):
        pred.update(ti, x, y)
    return pred


def predictor_errors(kind, direction=1, duration=1.0, ahead=1.0, noise=0.002, seeds=20):
    """1 s-ahead Euclidean errors (m) of PathPredictor with the natural structure, and the signs of ω."""
    t = obs_times(duration)
    t_future = t[-1] + ahead
    errors, signs = [], []
    for seed in range(seeds):
        pred = feed(PathPredictor(**NATURAL[kind]), kind, t, noisy(kind, t, seed, noise, direction))
        errors.append(np.linalg.norm(pred.predict(t_future)[0] - path(kind, [t_future], direction)[0]))
        signs.append(np.sign(pred.omega))
    return np.array(errors), np.array(signs)


def noisy_signal(n=40, t_start=2.0, seed=0):
    rng = np.random.default_rng(seed)
    t = t_start + np.sort(rng.uniform(0.0, 1.5, n))
    return t, np.sin(8.0 * t) + 0.5 * t + rng.normal(0.0, 0.01, n)


def run_rls(rls, t, y):
    for ti, yi in zip(t, y, strict=True):
        rls.update(ti, yi)
    return rls


# --- HybridRLS: the estimate ------------------------------------------------------------------


def test_update_returns_a_priori_error():
    rls = HybridRLS(1, 0.0)
    assert rls.update(0.0, 2.0) == 2.0
    before = rls.predict(0.1)
    assert rls.update(0.1, 3.0) == pytest.approx(3.0 - before)
    assert rls.n == 2 and rls.t0 == 0.0


def test_lambda_one_large_delta_is_ordinary_least_squares():
    t, y = noisy_signal()
    rls = run_rls(HybridRLS(2, 8.0, lam=1.0, delta=1e8), t, y)
    Phi = rls.features(t)
    theta = np.linalg.lstsq(Phi, y, rcond=None)[0]
    np.testing.assert_allclose(rls.theta, theta, atol=1e-6)
    t_new = np.linspace(t[-1], t[-1] + 0.5, 7)
    np.testing.assert_allclose(rls.predict(t_new), rls.features(t_new) @ theta, atol=1e-6)


def test_forgetting_is_weighted_least_squares_with_prior():
    t, y = noisy_signal()
    lam, delta = 0.9, 10.0
    rls = run_rls(HybridRLS(2, 8.0, lam=lam, delta=delta, time_scale=0.5), t, y)
    n = t.size
    Phi = rls.features(t)
    w = lam ** (n - 1 - np.arange(n))  # λ^(n−k), k = 1..n
    A = Phi.T @ (w[:, None] * Phi) + lam**n / delta * np.eye(Phi.shape[1])
    theta = np.linalg.solve(A, Phi.T @ (w * y))
    np.testing.assert_allclose(rls.theta, theta, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(rls.P, np.linalg.inv(A), rtol=1e-6, atol=1e-10)


def plain_rls(t, y, degree, omega, delta):
    """The paper's formulation, literally: absolute time, no scaling. Returns the predictor."""

    def phi(s):
        return np.array([s**k for k in range(degree + 1)] + [math.cos(omega * s), math.sin(omega * s)])

    theta, P = np.zeros(degree + 3), delta * np.eye(degree + 3)
    for ti, yi in zip(t, y, strict=True):
        K = P @ phi(ti) / (1.0 + phi(ti) @ P @ phi(ti))
        theta = theta + K * (yi - phi(ti) @ theta)
        P = P - np.outer(K, phi(ti) @ P)
    return lambda ts: np.array([phi(s) @ theta for s in ts])


@pytest.mark.parametrize("t_start", [0.0, 0.3])
def test_rescaled_time_predicts_like_plain_formulation(t_start):
    t = t_start + np.arange(30) / RATE
    y = 0.2 + 0.1 * t - 0.3 * t**2 + 0.05 * np.sin(10.0 * t + 0.4) + np.random.default_rng(1).normal(0, 1e-3, t.size)
    t_new = np.linspace(t[0], t[-1] + 0.3, 9)
    plain = plain_rls(t, y, 2, 10.0, delta=1e8)(t_new)
    rls = run_rls(HybridRLS(2, 10.0, delta=1e8, time_scale=0.25), t, y)
    np.testing.assert_allclose(rls.predict(t_new), plain, atol=1e-6)
    # the prior is on the rescaled coefficients, so a strong prior does change the fit
    strong = run_rls(HybridRLS(2, 10.0, delta=1e-2, time_scale=0.25), t, y)
    assert np.max(np.abs(strong.predict(t_new) - plain_rls(t, y, 2, 10.0, delta=1e-2)(t_new))) > 1e-3


def test_covariance_stays_symmetric():
    t, y = noisy_signal(n=200)
    rls = run_rls(HybridRLS(3, 8.0, lam=0.97), t, y)
    assert np.array_equal(rls.P, rls.P.T)


def test_omega_zero_has_no_trig_columns():
    rls = HybridRLS(2, 0.0)
    assert rls.n_features == 3 and rls.features(1.0).shape == (3,)
    assert HybridRLS(2, 0.5).n_features == 5


def test_predict_scalar_array_and_before_data():
    rls = HybridRLS(1, 1.0)
    assert rls.predict(3.0) == 0.0 and isinstance(rls.predict(3.0), float)
    np.testing.assert_array_equal(rls.predict(np.array([1.0, 2.0])), [0.0, 0.0])
    run_rls(rls, [0.0, 0.1, 0.2, 0.3], [1.0, 1.1, 1.2, 1.3])
    assert isinstance(rls.predict(0.5), float)
    assert rls.predict(np.ones((2, 3))).shape == (2, 3)


def test_reset_restores_initial_state():
    rls = run_rls(HybridRLS(1, 1.0, delta=50.0), [1.0, 2.0, 3.0], [1.0, 0.0, 2.0])
    rls.reset()
    assert rls.n == 0 and rls.t0 is None
    np.testing.assert_array_equal(rls.theta, np.zeros(4))
    np.testing.assert_array_equal(rls.P, 50.0 * np.eye(4))


# --- RLS core and PathRLS: the estimate ------------------------------------------------------------


def stacked_wls(rows, values, lam, delta):
    """Weighted least squares over observation times k = 1..n: weights λ^(n−k), prior λⁿ δ⁻¹ I.

    rows: (n, m, p), values: (n, m). Returns θ, the information matrix and the minimised cost.
    """
    n, p = rows.shape[0], rows.shape[-1]
    w = lam ** (n - 1 - np.arange(n))
    A = np.einsum("k,kmi,kmj->ij", w, rows, rows) + lam**n / delta * np.eye(p)
    theta = np.linalg.solve(A, np.einsum("k,kmi,km->i", w, rows, values))
    r = values - rows @ theta
    cost = float(np.sum(w[:, None] * r * r) + lam**n / delta * theta @ theta)
    return theta, A, cost


@pytest.mark.parametrize(("lam", "delta"), [(1.0, 1e8), (0.9, 10.0)])
@pytest.mark.parametrize("direction", [1, -1])
def test_coupled_circle_rls_is_stacked_weighted_least_squares(lam, delta, direction):
    t = obs_times(1.5)
    xy = noisy("circular", t, seed=4, direction=direction)
    rls = feed(PathRLS(1, direction * OMEGA_CIRCLE, "circle", lam=lam, delta=delta, time_scale=0.5), "", t, xy)
    assert rls.n == t.size and rls.n_features == 6
    theta, A, cost = stacked_wls(rls.features(t), xy, lam, delta)
    np.testing.assert_allclose(rls.theta, theta, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(rls.P, np.linalg.inv(A), rtol=1e-6, atol=1e-6 * np.abs(rls.P).max())
    assert rls.cost == pytest.approx(cost, rel=1e-6)


def test_coupled_rows_follow_the_documented_layout():
    rls = PathRLS((1, 2), -0.5, "circle", time_scale=2.0)
    rls.update(1.0, 0.0, 0.0)  # t0 = 1
    s = 3.0
    c, sn = math.cos(-0.5 * s), math.sin(-0.5 * s)
    np.testing.assert_allclose(
        rls.features(1.0 + s),
        [[1, s / 2, 0, 0, 0, c, -sn], [0, 0, 1, s / 2, (s / 2) ** 2, sn, c]],
        atol=1e-15,
    )


def test_rls_absorbs_several_rows_with_one_discount():
    rows = np.array([[[1.0, 0.5], [0.2, 1.0]], [[1.0, -0.3], [0.7, 0.1]], [[0.4, 2.0], [1.0, 1.0]]])
    values = np.array([[1.0, 2.0], [0.5, -1.0], [3.0, 0.2]])
    rls = RLS(2, lam=0.8, delta=5.0)
    errors = [rls.absorb(r, v) for r, v in zip(rows, values, strict=True)]
    assert rls.n == 3 and errors[0].shape == (2,) and errors[0][0] == 1.0
    theta, A, cost = stacked_wls(rows, values, 0.8, 5.0)
    np.testing.assert_allclose(rls.theta, theta, rtol=1e-10)
    np.testing.assert_allclose(rls.P, np.linalg.inv(A), rtol=1e-10)
    assert rls.cost == pytest.approx(cost, rel=1e-10)


@pytest.mark.parametrize(("oscillation", "models"), [("both", [(1, 2.0), (2, 2.0)]), ("x", [(1, 2.0), (2, 0.0)])])
def test_uncoupled_structures_equal_one_hybrid_rls_per_axis(oscillation, models):
    t = obs_times(1.0)
    xy = noisy("sinusoidal", t, seed=2)
    rls = feed(PathRLS((1, 2), 2.0, oscillation, lam=0.95, delta=100.0), "", t, xy)
    per_axis = [HybridRLS(*m, lam=0.95, delta=100.0) for m in models]
    for axis, f in enumerate(per_axis):
        run_rls(f, t, xy[:, axis])
    ts = np.linspace(0.0, 2.0, 9)
    np.testing.assert_allclose(rls.predict(ts), np.stack([f.predict(ts) for f in per_axis], axis=-1), atol=1e-9)
    assert rls.cost == pytest.approx(sum(f.cost for f in per_axis), rel=1e-9)


def test_y_structure_mirrors_x():
    t = obs_times(1.0)
    xy = noisy("sinusoidal", t, seed=2)
    fx = feed(PathRLS((0, 1), OMEGA_SINE, "x"), "", t, xy)
    fy = feed(PathRLS((1, 0), OMEGA_SINE, "y"), "", t, xy[:, ::-1])
    ts = np.linspace(0.0, 2.0, 5)
    np.testing.assert_allclose(fx.predict(ts), fy.predict(ts)[:, ::-1], atol=1e-9)
    assert PathRLS(1, 1.0, "y").n_features == 6 and PathRLS(1, 0.0, "circle").n_features == 4


@pytest.mark.parametrize("direction", [1, -1])
def test_noise_free_circle_recovered_in_both_directions(direction):
    t = obs_times(1.0)
    t_future = np.linspace(t[-1], t[-1] + 3.0, 31)
    truth = path("circular", t_future, direction)
    exact = feed(PathRLS(0, direction * OMEGA_CIRCLE, "circle", delta=1e10), "", t, path("circular", t, direction))
    np.testing.assert_allclose(exact.predict(t_future), truth, atol=1e-6)
    # the layout with ω > 0 only represents counter-clockwise motion, so the other sign does not fit
    wrong = feed(PathRLS(0, -direction * OMEGA_CIRCLE, "circle"), "", t, path("circular", t, direction))
    assert wrong.cost > 1e6 * max(exact.cost, 1e-20) and wrong.cost > 1e-4
    pred = feed(PathPredictor(**NATURAL["circular"], delta=1e10), "", t, path("circular", t, direction))
    assert pred.omega == direction * OMEGA_CIRCLE
    np.testing.assert_allclose(pred.predict(t_future), truth, atol=1e-6)


@pytest.mark.parametrize("kind", list(MODELS))
def test_noise_free_paths_are_recovered(kind):
    t = obs_times(1.0)
    t_future = np.linspace(t[-1], t[-1] + 2.0, 21)
    fitters = fit([(*MODELS[kind], 1.0, 1e10)] * 2, t, path(kind, t))  # the paper's model, λ = 1, δ = 1e10
    predicted = np.stack([f.predict(t_future) for f in fitters], axis=-1)
    np.testing.assert_allclose(predicted, path(kind, t_future), atol=1e-6)
    pred = feed(PathPredictor(**NATURAL[kind], delta=1e10), kind, t)
    np.testing.assert_allclose(pred.predict(t_future), path(kind, t_future), atol=1e-6)


# --- accuracy: 2 mm noise, 30 Hz, 1 s observed, ω known, 20 seeds ------------------------------------
# Measured 1 s-ahead mean (max) over seeds 0-19: line 2.3 (5.4) mm, circle CCW 2.1 (4.8) mm,
# circle CW 2.3 (5.6) mm, sinusoid 6.5 (18.3) mm. The max is asserted where it is under the bound too.


def test_noisy_line_one_second_ahead_under_5mm():
    errors, _ = predictor_errors("linear")
    assert errors.mean() < 0.005
    np.testing.assert_allclose(errors, ahead_errors("linear", [MODELS["linear"]] * 2), atol=1e-9)


@pytest.mark.parametrize("direction", [1, -1])
def test_noisy_circle_one_second_ahead_under_1cm(direction):
    errors, signs = predictor_errors("circular", direction)
    assert errors.mean() < 0.01 and errors.max() < 0.01
    assert np.all(signs == direction)  # the direction is found from the data for every seed


def test_noisy_sinusoid_one_second_ahead_under_1cm():
    # oscillation "x" with degree (0, 1): the sway has no drift across the track. With degree 1 on x
    # too the 1 s-ahead std of x alone is 46 mm (Gauss–Markov, see docs/rls.md).
    errors, _ = predictor_errors("sinusoidal")
    assert errors.mean() < 0.01


def test_paper_model_circle_from_two_seconds_under_1cm():
    errors = ahead_errors("circular", [MODELS["circular"]] * 2, duration=2.0)
    assert errors.mean() < 0.01


# --- estimate_omega -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kind", "degree", "omega"),
    [("circular", 0, OMEGA_CIRCLE), ("circular", 1, OMEGA_CIRCLE), ("sinusoidal", 1, OMEGA_SINE)],
)
def test_omega_recovered_on_clean_data(kind, degree, omega):
    t = obs_times(1.0)
    assert estimate_omega(t, path(kind, t), degree) == pytest.approx(omega, rel=1e-6)
    assert estimate_omega(t, path(kind, t)[:, 0], degree) == pytest.approx(omega, rel=1e-6)


@pytest.mark.parametrize("direction", [1, -1])
def test_omega_of_a_circle_is_signed_by_its_direction(direction):
    t = obs_times(1.0)
    xy = path("circular", t, direction)
    assert estimate_omega(t, xy, 0, oscillation="circle") == pytest.approx(direction * OMEGA_CIRCLE, rel=1e-6)
    assert estimate_omega(t, xy, (1, 0), oscillation="circle") == pytest.approx(direction * OMEGA_CIRCLE, rel=1e-6)


def test_omega_with_one_oscillating_axis_ignores_the_other():
    t = obs_times(1.0)
    xy = path("sinusoidal", t)
    assert estimate_omega(t, xy, (0, 1), oscillation="x") == pytest.approx(OMEGA_SINE, rel=1e-6)
    assert estimate_omega(t, xy[:, ::-1], (1, 0), oscillation="y") == pytest.approx(OMEGA_SINE, rel=1e-6)
    # the y column does not enter: replacing it changes nothing
    other = np.stack([xy[:, 0], np.random.default_rng(0).normal(size=t.size)], axis=-1)
    assert estimate_omega(t, other, 0, oscillation="x") == estimate_omega(t, xy, 0, oscillation="x")


@pytest.mark.parametrize("oscillation", ["both", "x", "y", "circle"])
@pytest.mark.parametrize("noise", [0.0, 0.005])
def test_omega_is_zero_on_a_line(noise, oscillation):
    t = obs_times(2.0)
    xy = noisy("linear", t, seed=3, noise=noise)
    assert estimate_omega(t, xy, 1, oscillation=oscillation) == 0.0


# Relative error of ω over seeds 0-19 at 2 mm, measured (mean / max):
#   circle (circle, degree 0):       2 s 1.7 % / 4.0 %,  3 s 0.8 % / 2.2 %,  4 s 0.3 % / 1.1 %
#   sinusoid ("x", degree (0, 1)):   2 s 7.2 % / 20 %,   3 s 0.5 % / 1.0 %,  4 s 0.15 % / 0.4 %
@pytest.mark.parametrize(
    ("kind", "degree", "oscillation", "omega"),
    [("circular", 0, "circle", OMEGA_CIRCLE), ("sinusoidal", (0, 1), "x", OMEGA_SINE)],
)
def test_omega_improves_as_data_accumulate(kind, degree, oscillation, omega):
    means = []
    for duration in (2.0, 3.0, 4.0):
        t = obs_times(duration)
        est = np.array([estimate_omega(t, noisy(kind, t, s), degree, oscillation=oscillation) for s in range(20)])
        rel = np.abs(est - omega) / omega
        means.append(rel.mean())
    assert means[0] > means[1] > means[2]
    assert rel.max() < 0.02  # 4 s: within 2 % for every seed


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(degree=-1), "degree"),
        (dict(degree=(1, 1, 1)), "degree"),
        (dict(omega_min=0.0), "omega_min"),
        (dict(omega_max=0.05), "omega_max"),
        (dict(n_grid=2), "n_grid"),
        (dict(min_gain=1.0), "min_gain"),
        (dict(oscillation="spiral"), "oscillation.*'spiral'"),
    ],
)
def test_estimate_omega_rejects_bad_arguments(kwargs, name):
    t = obs_times(1.0)
    args = dict(t=t, y=path("circular", t), degree=1) | kwargs
    with pytest.raises(ValueError, match=name):
        estimate_omega(**args)


def test_estimate_omega_rejects_bad_data():
    t = obs_times(1.0)
    with pytest.raises(ValueError, match="at least"):
        estimate_omega(t[:4], path("circular", t[:4]), 1)
    bad = path("circular", t)
    bad[3, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        estimate_omega(t, bad, 1)
    with pytest.raises(ValueError, match="shape"):
        estimate_omega(t, path("circular", t)[:-1], 1)
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        estimate_omega(t, path("circular", t)[:, 0], 1, oscillation="circle")


# --- validation -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(degree=-1), "degree"),
        (dict(degree=1.5), "degree"),
        (dict(degree=True), "degree"),
        (dict(omega=-0.1), "omega"),
        (dict(omega=math.inf), "omega"),
        (dict(omega=math.nan), "omega"),
        (dict(lam=0.0), "lam"),
        (dict(lam=1.01), "lam"),
        (dict(delta=0.0), "delta"),
        (dict(delta=math.inf), "delta"),
        (dict(time_scale=0.0), "time_scale"),
    ],
)
def test_hybrid_rls_rejects_bad_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        HybridRLS(**(dict(degree=1, omega=1.0) | kwargs))


def test_hybrid_rls_takes_one_degree():
    with pytest.raises(ValueError, match="degree"):
        HybridRLS((1, 1), 1.0)


@pytest.mark.parametrize(("t", "y"), [(math.nan, 1.0), (1.0, math.inf), (-math.inf, 0.0), (1.0, "a")])
def test_hybrid_rls_rejects_non_finite_observation_unchanged(t, y):
    rls = run_rls(HybridRLS(1, 1.0), [0.0, 0.1], [1.0, 2.0])
    theta, P = rls.theta.copy(), rls.P.copy()
    with pytest.raises(ValueError, match="observation"):
        rls.update(t, y)
    assert rls.n == 2
    np.testing.assert_array_equal(rls.theta, theta)
    np.testing.assert_array_equal(rls.P, P)


def test_first_observation_rejected_does_not_set_t0():
    rls = HybridRLS(1, 0.0)
    with pytest.raises(ValueError):
        rls.update(5.0, math.nan)
    assert rls.t0 is None and rls.n == 0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(omega="fast"), "omega"),
        (dict(omega=-1.0), "omega"),
        (dict(degree=-1), "degree"),
        (dict(lam=2.0), "lam"),
        (dict(delta=-1.0), "delta"),
        (dict(converge_tol=0.0), "converge_tol"),
        (dict(min_observations=0), "min_observations"),
        (dict(horizon=-1.0), "horizon"),
        (dict(horizon=math.nan), "horizon"),
        (dict(converge_count=0), "converge_count"),
        (dict(omega_auto_min_obs=3), "omega_auto_min_obs"),
        (dict(omega_bounds=(0.0, 1.0)), "omega_bounds"),
        (dict(omega_bounds=(2.0, 1.0)), "omega_bounds"),
        (dict(oscillation="spiral"), "oscillation.*'spiral'"),
        (dict(oscillation=None), "oscillation.*None"),
        (dict(degree=(1,)), "degree"),
        (dict(degree=(1, -1)), "degree"),
        (dict(omega_refresh=0), "omega_refresh"),
        (dict(omega_tol=0.0), "omega_tol"),
    ],
)
def test_path_predictor_rejects_bad_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        PathPredictor(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(oscillation="xy"), "oscillation.*'xy'"),
        (dict(omega=-1.0), "omega"),
        (dict(omega=-1.0, oscillation="x"), "omega"),
        (dict(omega=math.nan, oscillation="circle"), "omega"),
        (dict(degree=(0, 1, 2)), "degree"),
        (dict(degree=(0, True)), "degree"),
        (dict(lam=0.0), "lam"),
        (dict(time_scale=-1.0), "time_scale"),
    ],
)
def test_path_rls_rejects_bad_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        PathRLS(**(dict(degree=1, omega=1.0) | kwargs))


def test_path_rls_rejects_non_finite_observation_unchanged():
    rls = feed(PathRLS(1, 1.0, "circle"), "circular", obs_times(0.2))
    theta, P, cost = rls.theta.copy(), rls.P.copy(), rls.cost
    with pytest.raises(ValueError, match="observation y"):
        rls.update(1.0, 0.5, math.nan)
    assert rls.n == 6 and rls.cost == cost
    np.testing.assert_array_equal(rls.theta, theta)
    np.testing.assert_array_equal(rls.P, P)


# --- PathPredictor ----------------------------------------------------------------------------------


def test_predictor_converges_only_after_min_observations():
    pred = PathPredictor(degree=1, omega=0.0, min_observations=8, converge_count=3, converge_tol=1e-4)
    t = obs_times(1.0)
    states = [feed(pred, "linear", [ti]).converged() for ti in t[:12]]
    assert states == [False] * 7 + [True] * 5
    assert pred.n == 12 and pred.last_t == t[11]


def test_predictor_convergence_needs_consecutive_small_changes():
    pred = PathPredictor(degree=1, omega=0.0, min_observations=1, converge_count=3, converge_tol=1e-4)
    states = [feed(pred, "linear", [ti]).converged() for ti in obs_times(0.2)]
    # two updates to determine the line, then three small changes
    assert states == [False, False, False, False, True, True]


def test_predictor_predict_shape_and_accuracy():
    pred = feed(PathPredictor(degree=0, omega=OMEGA_CIRCLE, delta=1e10), "circular", obs_times(1.0))
    ts = np.linspace(1.0, 2.0, 5)
    out = pred.predict(ts)
    assert out.shape == (5, 2)
    np.testing.assert_allclose(out, path("circular", ts), atol=1e-6)
    assert pred.predict(1.5).shape == (1, 2)


def test_predictor_auto_matches_known_omega():
    t = obs_times(2.0)
    auto = PathPredictor(degree=1, omega="auto", omega_auto_min_obs=30, converge_tol=1e-3)
    for i, (ti, (x, y)) in enumerate(zip(t, path("sinusoidal", t), strict=True)):
        auto.update(ti, x, y)
        if i < 29:
            assert auto.omega is None and not auto.converged()
            with pytest.raises(RuntimeError, match="omega"):
                auto.predict(ti)
    assert auto.omega == pytest.approx(OMEGA_SINE, rel=1e-6)
    known = feed(PathPredictor(degree=1, omega=auto.omega, converge_tol=1e-3), "sinusoidal", t)
    ts = np.linspace(0.0, 3.0, 13)
    # the replay solves the weighted normal equations in one batch; the known-ω fit is the recursion
    np.testing.assert_allclose(auto.predict(ts), known.predict(ts), rtol=1e-11, atol=1e-12)
    assert auto.converged() == known.converged()


def test_predictor_auto_on_line_uses_no_trig():
    pred = feed(PathPredictor(degree=1, omega="auto"), "linear", obs_times(1.0))
    assert pred.omega == 0.0
    np.testing.assert_allclose(pred.predict([2.0]), path("linear", [2.0]), atol=1e-6)


def test_predictor_predict_before_data_raises():
    with pytest.raises(RuntimeError, match="no observation"):
        PathPredictor().predict([0.0])


def test_predictor_rejects_non_finite_observation_unchanged():
    pred = feed(PathPredictor(degree=1, omega=0.0), "linear", obs_times(0.5))
    before = pred.predict([1.0])
    n, last_t = pred.n, pred.last_t
    for bad in [(math.nan, 0.6, 0.4), (1.0, math.inf, 0.4), (1.0, 0.6, math.nan)]:
        with pytest.raises(ValueError, match="observation"):
            pred.update(*bad)
    assert (pred.n, pred.last_t) == (n, last_t)
    np.testing.assert_array_equal(pred.predict([1.0]), before)


def test_predictor_reset():
    pred = feed(PathPredictor(degree=1, omega="auto"), "sinusoidal", obs_times(1.0))
    assert pred.omega is not None
    pred.reset()
    assert pred.omega is None and pred.n == 0 and pred.last_t is None and not pred.converged()
    with pytest.raises(RuntimeError):
        pred.predict([0.0])


def test_predictor_auto_circle_matches_known_magnitude():
    t = obs_times(2.0)
    xy = noisy("circular", t, seed=5, direction=-1)
    auto = feed(PathPredictor(degree=0, omega="auto", oscillation="circle"), "", t, xy)
    assert auto.omega < 0  # clockwise
    known = feed(PathPredictor(degree=0, omega=abs(auto.omega), oscillation="circle"), "", t, xy)
    assert known.omega == auto.omega
    ts = np.linspace(0.0, 4.0, 9)
    np.testing.assert_allclose(auto.predict(ts), known.predict(ts), rtol=1e-11, atol=1e-12)  # batch vs recursion


@pytest.mark.parametrize(
    ("kind", "kwargs"),
    [("circular", dict(degree=0, oscillation="circle")), ("sinusoidal", dict(degree=(0, 1), oscillation="x"))],
)
def test_predictor_auto_omega_is_re_estimated_and_deterministic(kind, kwargs):
    t = obs_times(4.0)
    xy = noisy(kind, t, seed=1)
    true = OMEGA_CIRCLE if kind == "circular" else OMEGA_SINE
    runs = []
    for _ in range(2):
        pred, omegas = PathPredictor(omega="auto", omega_stable=1, **kwargs), []
        for i, (ti, (x, y)) in enumerate(zip(t, xy, strict=True)):
            pred.update(ti, x, y)
            if i + 1 in (30, 60, 120):
                omegas.append(pred.omega)
        runs.append((omegas, pred.predict(t[-1] + np.arange(4.0)), pred.converged()))
    (omegas, predicted, converged), again = runs
    assert omegas == again[0] and converged == again[2]
    np.testing.assert_array_equal(predicted, again[1])
    # not frozen at the first estimate: after 4 s it is the estimate from all 120 observations
    assert omegas[2] == estimate_omega(t, xy, kwargs["degree"], oscillation=kwargs["oscillation"])
    assert abs(omegas[2] - true) / true < 0.02 and abs(omegas[2] - true) < abs(omegas[0] - true)
    assert converged


@pytest.mark.parametrize(("stable", "first"), [(1, 40), (3, 60)])
def test_predictor_auto_convergence_waits_for_a_stable_omega(stable, first):
    # a clean line: the prediction is settled after a few observations, ω = 0 is estimated at 30
    # and confirmed by each re-estimate 10 observations apart; converged() turns true once `stable`
    # consecutive re-estimates agree
    pred = PathPredictor(degree=1, omega="auto", min_observations=5, converge_tol=1e-4, omega_stable=stable)
    states = [feed(pred, "linear", [ti]).converged() for ti in obs_times(2.5)]
    assert states.index(True) == first - 1 and all(states[first - 1 :])
    known = PathPredictor(degree=1, omega=0.0, min_observations=5, converge_tol=1e-4)
    assert [feed(known, "linear", [ti]).converged() for ti in obs_times(1.5)].index(True) < 10


def test_predictor_omega_is_read_only():
    pred = PathPredictor(degree=0, omega=OMEGA_CIRCLE, oscillation="circle")
    assert pred.omega == OMEGA_CIRCLE  # counter-clockwise until data say otherwise
    with pytest.raises(AttributeError):
        pred.omega = 1.0


@pytest.mark.parametrize("lam", [1.0, 0.95])
def test_prediction_std_matches_monte_carlo(lam):
    """Over 1000 noisy fits of a line (30 Hz, 2 mm, 1 s of data) the RMS prediction error 0.5 and 1.5 s ahead
    is what prediction_std says, within ±15 % (for λ < 1 only with the sandwich covariance P S P)."""
    rng = np.random.default_rng(1234)
    t = np.arange(0.0, 1.0, 1 / 30)
    horizons = t[-1] + np.array([0.5, 1.5])

    def truth(ts):
        return np.stack([0.6 + 0 * ts, 0.4 - 0.1 * ts], axis=-1)

    errors, stds = [], []
    for _ in range(1000):
        fit = PathRLS((1, 1), 0.0, lam=lam)
        for ti, (x, y) in zip(t, truth(t) + rng.normal(0.0, 0.002, (len(t), 2)), strict=True):
            fit.update(ti, x, y)
        errors.append(np.linalg.norm(fit.predict(horizons) - truth(horizons), axis=-1))
        stds.append(fit.prediction_std(horizons))
    empirical = np.sqrt(np.mean(np.square(errors), axis=0))
    claimed = np.sqrt(np.mean(np.square(stds), axis=0))
    assert np.all(np.abs(claimed / empirical - 1) < 0.15), (claimed, empirical)


def test_a_negative_prediction_variance_is_an_error_not_a_zero():
    fit = PathRLS((1, 1), 0.0)
    for ti in np.arange(0.0, 1.0, 0.1):
        fit.update(ti, 0.6 + 0.001 * np.sin(40 * ti), 0.4 - 0.1 * ti)
    fit.S = -fit.S  # a covariance that lost its meaning (negative definite)
    with pytest.raises(FloatingPointError, match="negative prediction variance"):
        fit.prediction_std(np.array([1.5]))


@pytest.mark.parametrize("lam", [1.0, 0.98])
@pytest.mark.parametrize(("oscillation", "degree", "omega"), [("circle", 0, -1.3), ("y", 1, 1.57), ("both", 2, 0.0)])
def test_the_batch_absorb_is_the_recursion(lam, oscillation, degree, omega):
    """PathRLS.update_all (one solve) against N calls of update (the paper's recursion): θ, P, S, cost, weight."""
    rng = np.random.default_rng(3)
    t = np.arange(300) / 60.0
    x = 0.6 + 0.15 * np.cos(1.3 * t) + rng.normal(0, 0.002, t.size)
    y = 0.15 * np.sin(1.3 * t) + rng.normal(0, 0.002, t.size)
    recursion, batch = PathRLS(degree, omega, oscillation, lam=lam), PathRLS(degree, omega, oscillation, lam=lam)
    for row in zip(t, x, y, strict=True):
        recursion.update(*row)
    batch.update_all(t, x, y)
    assert (batch.n, batch.t0) == (recursion.n, recursion.t0)
    for name in ("theta", "P", "S"):
        a, b = getattr(recursion, name), getattr(batch, name)
        assert np.max(np.abs(a - b)) <= 1e-8 * np.max(np.abs(a)), name
    assert batch.cost == pytest.approx(recursion.cost, rel=1e-8)
    assert batch.weight == pytest.approx(recursion.weight, rel=1e-12)
    with pytest.raises(ValueError, match="reset state"):
        batch.update_all(t, x, y)


def test_a_provisional_convergence_needs_all_but_a_stable_omega():
    """On a sinusoid with ω estimated, the fit settles on each new estimate before the estimates agree: converged
    (provisional=True) comes first, converged() once the estimate is stable; with ω given, both at once."""
    t = np.arange(0.0, 6.0, 1 / 60)
    x, y = 0.6 + 0.08 * np.sin(1.5 * t), 0.6 - 0.3 * t
    first = {}
    for omega in ("auto", 1.5):
        pred = PathPredictor(degree=(0, 1), omega=omega, oscillation="x", converge_tol=0.005)
        for ti, xi, yi in zip(t, x, y, strict=True):
            pred.update(ti, xi, yi)
            for provisional in (True, False):
                if pred.converged(provisional=provisional):
                    first.setdefault((omega, provisional), ti)
    assert first[("auto", True)] < first[("auto", False)]
    assert first[(1.5, True)] == first[(1.5, False)]
