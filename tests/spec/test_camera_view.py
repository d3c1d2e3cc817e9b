"""The camera frustum test (pure numpy), analytically."""

import math

import numpy as np

from dgrasp.spec.camera_view import in_view

EYE, TARGET, UP = (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)  # looking straight down, image up along +x


def test_points_inside_and_outside_a_downward_camera():
    t = math.tan(math.radians(30))  # fov 60°, aspect 2: half-widths z·tan 30° (image y) and 2·z·tan 30° (image x)
    points = [
        (0, 0, 0),  # on the axis
        (0, 0, 1.5),  # behind the eye
        (0, 0, -10),  # beyond the far plane (11 m away)
        (0.99 * t, 0, 0),  # just inside the vertical half-angle
        (1.01 * t, 0, 0),  # just outside it
        (0, 1.99 * t, 0),  # inside the wider horizontal half-angle
        (0, 2.01 * t, 0),
    ]
    got = in_view(points, EYE, TARGET, UP, 60.0, 2.0, 0.05, 4.0)
    assert got.tolist() == [True, False, False, True, False, True, False]


def test_the_margin_admits_a_sphere_that_reaches_into_the_view():
    t = math.tan(math.radians(30))
    edge = np.array([[t + 0.02, 0.0, 0.0]])  # 0.02 m beyond the edge along x: 0.02·cos 30° from the plane
    assert not in_view(edge, EYE, TARGET, UP, 60.0, 1.0, 0.05, 4.0, radius=0.015)[0]
    assert in_view(edge, EYE, TARGET, UP, 60.0, 1.0, 0.05, 4.0, radius=0.02 * math.cos(math.radians(30)) + 1e-9)[0]


def test_degenerate_or_non_finite_cameras_see_nothing():
    p = [(0.0, 0.0, 0.0)]
    assert not in_view(p, EYE, EYE, UP, 60.0, 1.0, 0.05, 4.0).any()
    assert not in_view(p, EYE, TARGET, (0.0, 0.0, 1.0), 60.0, 1.0, 0.05, 4.0).any()  # looking along up
    assert not in_view(p, (0.0, 0.0, 1e308 * 10), TARGET, UP, 60.0, 1.0, 0.05, 4.0).any()
