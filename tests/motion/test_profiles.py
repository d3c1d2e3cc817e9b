"""Speed profiles and belts at any pose (pure): position and velocity exact for every profile, by oracles."""

import math

import numpy as np
import pytest

from dgrasp.motion import paths, profiles
from dgrasp.spec import ExperimentSpec, with_overrides

PROFILES = {
    "step": ["path.profile.type=step", "path.profile.at=0.8", "path.profile.to=0.3"],
    "step down": ["path.profile.type=step", "path.profile.at=0.5", "path.profile.to=0.05"],
    "ramp": ["path.profile.type=ramp", "path.profile.at=0.5", "path.profile.to=0.3", "path.profile.duration=0.7"],
    "stop_and_go": ["path.profile.type=stop_and_go", "path.profile.run_s=0.7", "path.profile.stop_s=0.4"],
    "segments": ["path.profile.type=segments"],
    "random": ["path.profile.type=random", "path.profile.rate=3"],
    "modulated": ["path.profile.type=modulated", "path.profile.amplitude=0.5", "path.profile.period=1.3"],
}
TYPES = {
    "linear": [],
    "sinusoidal": ["path.type=sinusoidal"],
    "circular": ["path.type=circular"],
    "turned": ["path.angle=30", "path.x=0.4"],
    "posed": ["path.pose.distance=[0.35, 0.45]", "path.pose.angle=[-30, 30]"],
}


def path_of(sets, seed=0, offset=0.0):
    spec = with_overrides(ExperimentSpec(), sets)
    return paths.from_spec(spec.path, offset, np.random.default_rng(seed), base=(0.2, 0.0))


def far_from(changes, t, guard):
    return np.all(np.abs(t[:, None] - np.asarray(changes)[None, :]) > guard, axis=1) if len(changes) else t == t


@pytest.mark.parametrize("name", list(PROFILES))
def test_distance_is_the_integral_of_the_speed(name):
    run = path_of(PROFILES[name]).profile.run
    t = np.linspace(0.0, 8.0, 400_001)
    v = run.speed(t)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    jumps = len(run.changes(8.0))
    # the trapezoid rule is exact on linear pieces; each jump costs it at most |Δv|·dt/2
    assert np.abs(run.distance(t) - integral).max() <= 1e-9 + jumps * 0.3 * 2e-5 / 2
    assert run.distance(0.0) == 0.0 and run.speed(0.0) == pytest.approx(0.1)


@pytest.mark.parametrize("kind", list(TYPES))
@pytest.mark.parametrize("name", list(PROFILES))
def test_velocity_is_the_derivative_of_position_for_every_profile(kind, name):
    path = path_of(TYPES[kind] + PROFILES[name], offset=0.01)
    t = np.linspace(-0.3, 6.0, 700)
    h = 1e-6
    keep = far_from(path.profile.run.changes(6.0), t, 10 * h) & (np.abs(t) > 10 * h)
    numeric = (path.position(t + h) - path.position(t - h)) / (2 * h)
    assert np.allclose(path.velocity(t)[keep], numeric[keep], atol=1e-6)
    assert np.allclose(np.linalg.norm(path.velocity(t), axis=1)[keep & (t > 0)], speed_of(path, t)[keep & (t > 0)])


def speed_of(path, t):
    """|velocity| expected: the profile's speed times the tangent's length (1 but for the sinusoid's sway)."""
    return np.asarray(path.profile.speed_at(t)) * np.linalg.norm(path.tangent(path.arc(t)), axis=1)


def test_a_constant_profile_is_the_unchanged_path():
    spec = ExperimentSpec()
    path = paths.from_spec(spec.path)
    assert path.profile.run is None and math.isnan(path.profile.first_change)
    t = np.linspace(-0.25, 5.0, 300)
    old = np.stack([np.full_like(t, 0.6), 0.4 + -1 * np.asarray(path.profile.distance(t))], axis=-1)
    assert np.array_equal(path.position(t), old)


def test_akinolas_segments_fall_from_one_to_point_six_over_equal_lengths():
    run = profiles.segments(0.1, 10, 0.6, 1.0)
    assert np.allclose(run.a, 0.1 * np.linspace(1.0, 0.6, 10))
    assert np.allclose(run.distance(run.T), np.arange(10) * 0.1)  # each segment is 0.1 m long
    assert run.speed(run.T[-1] + 100.0) == pytest.approx(0.06)  # the last speed holds beyond the 1 m
    assert run.first_change == pytest.approx(0.1 / 0.1)


def test_step_ramp_and_stop_and_go_by_hand():
    assert profiles.step(0.1, 0.8, 0.3).distance(1.0) == pytest.approx(0.08 + 0.06)
    ramp = profiles.ramp(0.1, 0.5, 0.3, 1.0)
    assert ramp.distance(2.0) == pytest.approx(0.05 + 0.2 + 0.15)
    assert list(ramp.changes(5.0)) == [0.5, 1.5]
    sg = profiles.StopAndGo(0.2, 1.0, 0.5)
    assert sg.distance(3.0) == pytest.approx(0.2 * 2.0)  # 1 s run, stop, 1 s run, 0.5 s stop … at t = 3: 2 s of running
    assert sg.speed(1.2) == 0.0 and sg.speed(1.6) == 0.2
    assert list(sg.changes(3.1)) == [1.0, 1.5, 2.5, 3.0]


def test_modulated_in_closed_form():
    run = profiles.Modulated(0.1, 0.5, 2.0)
    assert run.speed(0.5) == pytest.approx(0.15)
    assert run.distance(2.0) == pytest.approx(0.2)  # a whole period averages out
    assert run.first_change == 0.0


def test_random_changes_are_a_poisson_process_with_uniform_speeds():
    """Monte Carlo over 200 trials' draws: gaps exponential with mean 1/rate, speeds uniform in [low, high]."""
    gaps, speeds = [], []
    for seed in range(200):
        run = profiles.random_steps(0.1, 2.0, 0.05, 0.3, np.random.default_rng(seed))
        t = run.T[run.T < 20.0]
        gaps += list(np.diff(t))
        speeds += list(run.a[1 : len(t)])
    gaps, speeds = np.array(gaps), np.array(speeds)
    n = len(gaps)
    assert abs(gaps.mean() - 0.5) < 4 * 0.5 / math.sqrt(n)  # exponential: std = mean
    assert abs(np.mean(gaps > 0.5) - math.exp(-1)) < 0.02
    assert speeds.min() >= 0.05 and speeds.max() <= 0.3
    assert abs(speeds.mean() - 0.175) < 4 * 0.25 / math.sqrt(12 * len(speeds))
    same = profiles.random_steps(0.1, 2.0, 0.05, 0.3, np.random.default_rng(3))
    again = profiles.random_steps(0.1, 2.0, 0.05, 0.3, np.random.default_rng(3))
    assert np.array_equal(same.T, again.T) and np.array_equal(same.a, again.a)
    assert len(profiles.random_steps(0.1, 2.0, 0.05, 0.3, None).changes(100.0)) == 0


def test_a_range_is_drawn_uniformly_and_its_midpoint_without_a_generator():
    sets = ["path.profile.type=step", "path.profile.at=[0.3, 1.5]", "path.profile.to=0.3"]
    draws = [path_of(sets, seed=s).profile.first_change for s in range(400)]
    assert min(draws) >= 0.3 and max(draws) <= 1.5
    assert abs(np.mean(draws) - 0.9) < 4 * 1.2 / math.sqrt(12 * 400)
    spec = with_overrides(ExperimentSpec(), sets)
    assert paths.from_spec(spec.path).profile.first_change == pytest.approx(0.9)


def test_a_turned_belt_runs_along_its_angle_from_upstream_of_its_reference_point():
    spec = with_overrides(ExperimentSpec(), ["path.angle=30", "path.x=0.5", "path.start_distance=0.4"])
    path = paths.from_spec(spec.path)
    a = math.radians(30)
    assert np.allclose(path.position(0.0), [0.5 - 0.4 * math.cos(a), -0.4 * math.sin(a)])
    assert path.heading(1.0) == pytest.approx(a)
    assert np.allclose(path.velocity(1.0), [0.1 * math.cos(a), 0.1 * math.sin(a)])


@pytest.mark.parametrize("direction", [1, -1])
def test_a_posed_belt_lies_at_its_distance_across_its_angle(direction):
    sets = ["path.pose.distance=[0.3, 0.7]", "path.pose.angle=[-90, 90]", f"path.direction={direction}"]
    spec = with_overrides(ExperimentSpec(), [*sets, "scene.table_x=[-0.5, 1.2]", "scene.table_y=[-1.2, 1.2]"])
    base = np.array([0.2, 0.0])
    for seed in range(20):
        path = paths.from_spec(spec.path, rng=np.random.default_rng(seed), base=base)
        d, phi = path.pose.distance, path.pose.angle
        assert 0.3 <= d <= 0.7 and -90 <= phi <= 90
        radial = np.array([math.cos(math.radians(phi)), math.sin(math.radians(phi))])
        p = path.position(np.linspace(0, 10, 5)) - base
        assert np.allclose(p @ radial, d)  # every point of the centre line is d from the base along the radial
        cross = radial[0] * path.axis[1] - radial[1] * path.axis[0]
        assert cross == pytest.approx(direction)  # counter-clockwise around the base for +1
        assert np.allclose(path.position(0.0), base + d * radial - 0.4 * path.axis)


def test_the_sinusoid_sways_away_from_the_robot_across_a_turned_belt():
    spec = with_overrides(ExperimentSpec(), ["path.type=sinusoidal", "path.angle=0", "path.x=0.5", "path.ramp=0"])
    path = paths.from_spec(spec.path)
    p = path.position(np.linspace(0, 4, 200))
    assert np.allclose(p[:, 0], 0.5 - 0.4 + 0.1 * np.linspace(0, 4, 200))
    assert p[:, 1].max() == pytest.approx(0.08, abs=1e-3) and p[:, 1].min() == pytest.approx(-0.08, abs=1e-3)
