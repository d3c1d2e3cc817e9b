import numpy as np
import pytest

from dgrasp.motion import paths
from dgrasp.spec import ExperimentSpec, with_overrides


def numeric_velocity(path, t, h=1e-5):
    return (path.position(t + h) - path.position(t - h)) / (2 * h)


@pytest.mark.parametrize("ramp", [0.0, 0.5])
def test_speed_profile_distance_is_the_integral_of_speed(ramp):
    prof = paths.SpeedProfile(0.3, ramp)
    t = np.linspace(-ramp, 2.0, 2001)
    integral = np.concatenate([[0], np.cumsum(0.5 * (prof.speed_at(t[1:]) + prof.speed_at(t[:-1])) * np.diff(t))])
    assert np.allclose(prof.distance(t) - prof.distance(t[0]), integral, atol=1e-6)
    assert prof.distance(0.0) == pytest.approx(0.0)
    assert prof.speed_at(0.0) == pytest.approx(0.3)
    assert prof.speed_at(-ramp - 1) == 0.0


@pytest.mark.parametrize("kind", ["linear", "sinusoidal", "circular"])
def test_velocity_is_the_derivative_of_position(kind):
    spec = with_overrides(ExperimentSpec(), [f"path.type={kind}", "path.speed=0.2"])
    path = paths.from_spec(spec.path, offset=0.01)
    t = np.linspace(-0.4, 3.0, 50)
    assert np.allclose(path.velocity(t), numeric_velocity(path, t), atol=1e-6)
    v = path.velocity(t)
    moving = np.linalg.norm(v, axis=1) > 1e-6
    assert np.allclose(path.heading(t)[moving], np.arctan2(v[moving, 1], v[moving, 0]))


def test_linear_path_starts_at_start_y_and_moves_at_speed():
    spec = with_overrides(ExperimentSpec(), ["path.speed=0.3", "path.direction=1", "path.start_y=-0.4"])
    path = paths.from_spec(spec.path)
    assert np.allclose(path.position(0.0), [0.6, -0.4])
    assert np.allclose(path.position(2.0), [0.6, 0.2])
    assert path.heading(1.0) == pytest.approx(np.pi / 2)


def test_circle_keeps_its_radius_and_angular_rate():
    spec = with_overrides(ExperimentSpec(), ["path.type=circular", "path.speed=0.1", "path.radius=0.15"])
    path = paths.from_spec(spec.path)
    t = np.linspace(-0.5, 10, 500)
    r = np.linalg.norm(path.position(t) - np.array([0.6, 0.0]), axis=1)
    assert np.allclose(r, 0.15)
    assert np.allclose(path.position(0.0), [0.6, 0.15])  # start_angle 90°
    assert path.omega == pytest.approx(0.1 / 0.15)
    a0, a1 = (np.arctan2(*(path.position(s) - [0.6, 0.0])[::-1]) for s in (1.0, 1.5))
    assert np.angle(np.exp(1j * (a1 - a0))) == pytest.approx(0.5 * 0.1 / 0.15)


def test_sinusoid_at_constant_speed_is_x0_plus_a_sin_2pi_f_t():
    spec = with_overrides(ExperimentSpec(), ["path.type=sinusoidal", "path.ramp=0"])
    path = paths.from_spec(spec.path)
    t = np.linspace(0, 8, 200)
    p = path.position(t)
    assert np.allclose(p[:, 0], 0.6 + 0.08 * np.sin(2 * np.pi * 0.25 * t))
    assert np.allclose(p[:, 1], 0.4 - 0.1 * t)


def test_offset_shifts_the_start_along_the_path():
    spec = ExperimentSpec()
    assert np.allclose(paths.from_spec(spec.path, offset=0.02).position(0.0), [0.6, 0.38])
