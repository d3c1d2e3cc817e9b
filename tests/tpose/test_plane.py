"""The t_pose plane: trilinear lookup (pure), and a small plane measured against executed moves (sim)."""

import math

import numpy as np
import pytest

from dgrasp.spec import ExperimentSpec, with_overrides
from dgrasp.tpose.lookup import TPosePlane, TPoseTable


def plane_of(fn, nx=4, ny=5, nk=6):
    x, y = np.linspace(0.2, 0.8, nx), np.linspace(-0.4, 0.4, ny)
    yaw = np.arange(nk) * math.pi / nk
    X, Y, K = np.meshgrid(x, y, yaw, indexing="ij")
    return TPosePlane(x, y, yaw, fn(X, Y, K), {"pregrasp": [0.6, 0.0], "yaw": 0.0})


def test_the_lookup_is_exact_on_trilinear_functions_and_periodic_in_yaw():
    plane = plane_of(lambda x, y, k: 1.0 + 0.5 * x - 0.3 * y + 0.2 * x * y)
    rng = np.random.default_rng(0)
    p = np.column_stack([rng.uniform(0.2, 0.8, 50), rng.uniform(-0.4, 0.4, 50)])
    yaws = rng.uniform(-10, 10, 50)
    assert np.allclose(plane.at(p, yaws), 1.0 + 0.5 * p[:, 0] - 0.3 * p[:, 1] + 0.2 * p[:, 0] * p[:, 1])
    turning = plane_of(lambda x, y, k: np.cos(2 * k))  # π-periodic: a grasp and its half turn are the same
    assert np.allclose(turning.at(p, yaws), turning.at(p, yaws + np.pi))
    on_grid = turning.at(np.array([[0.4, 0.0]] * 6), turning.yaw)
    assert np.allclose(on_grid, np.cos(2 * turning.yaw))


def test_the_lookup_never_extrapolates_nor_reads_past_an_unreachable_point():
    t = plane_of(lambda x, y, k: 1.0 + 0 * x)
    holey = TPosePlane(t.x, t.y, t.yaw, np.where(np.isclose(t.t * 0 + t.x[:, None, None], 0.8), np.nan, t.t), t.key)
    assert np.isnan(t.at(np.array([[0.9, 0.0], [0.5, 0.5]]), np.zeros(2))).all()
    assert np.isnan(holey.at(np.array([[0.75, 0.0]]), np.zeros(1)))[0]
    assert holey.at(np.array([[0.45, 0.0]]), np.zeros(1))[0] == pytest.approx(1.0)
    assert t(0.1) == pytest.approx(1.0)  # along the pre-grasp line, as the line table reads


def test_the_line_table_reads_points_by_their_y():
    table = TPoseTable.from_points([0.4, 0.0, -0.4], [1.0, 0.5, 1.0])
    assert np.allclose(table.at(np.array([[0.1, 0.2], [0.9, -0.2]]), None), [0.75, 0.75])


def test_which_table_the_planner_reads():
    from dgrasp.tpose.plane import uses_plane

    assert not uses_plane(ExperimentSpec())
    assert uses_plane(with_overrides(ExperimentSpec(), ["path.angle=30"]))
    assert uses_plane(with_overrides(ExperimentSpec(), ["path.pose.distance=0.4", "path.pose.angle=0"]))
    assert uses_plane(with_overrides(ExperimentSpec(), ["planner.tpose_grid=plane"]))
    assert not uses_plane(with_overrides(ExperimentSpec(), ["path.angle=30", "planner.tpose_grid=line"]))


@pytest.mark.sim
def test_a_small_plane_matches_executed_moves_and_is_cached():
    """A plane over a 0.4 m × 0.4 m patch of table: the planned times it holds match executed moves within
    0.01 s at its own grid points, its lookup between them within 0.2 s, and a second call reads the cache."""
    from dgrasp.tpose import cache
    from dgrasp.tpose import plane as tpose_plane

    sets = ["arm.hover=0.25", "scene.table_x=[0.4, 0.8]", "scene.table_y=[-0.2, 0.2]", "path.start_y=0.15"]
    spec = with_overrides(ExperimentSpec(), [*sets, "path.ramp=0", "planner.tpose_grid=plane"])
    plane = cache.plane(spec)
    assert plane.t.shape == (5, 5, tpose_plane.PLANE_YAWS) and plane.reachable > 0.8
    assert np.array_equal(cache.plane(spec).t, plane.t, equal_nan=True)
    check = tpose_plane.lookup_check(spec, plane, 6, seed=1)
    assert check["offset"].abs().max() < 0.01  # planned moves take their planned time
    assert check["lookup_error"].abs().max() < 0.2
