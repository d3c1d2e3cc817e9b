"""The t_pose line table's lookup: linear between measured points, NaN outside them or next to an unreachable one."""

import numpy as np
import pytest

from dgrasp.tpose.lookup import TPoseTable


def test_tpose_table_interpolates_and_never_extrapolates():
    table = TPoseTable.from_points([0.4, 0.2, 0.0, -0.2], [1.0, 0.8, np.nan, 1.2])
    assert table(0.3) == pytest.approx(0.9)
    assert table(0.4) == pytest.approx(1.0)
    assert np.isnan(table(0.5)) and np.isnan(table(-0.3))
    assert np.isnan(table(0.1)) and np.isnan(table(-0.1))  # next to an unreachable point
    assert np.allclose(table(np.array([0.2, 0.3])), [0.8, 0.9])
    assert table.reachable_range == (-0.2, 0.4)


def test_a_plane_and_a_line_table_never_share_a_cache_file():
    from dgrasp.spec import load_spec
    from dgrasp.tpose import cache
    from tests.conftest import EXPERIMENTS

    posed = load_spec(EXPERIMENTS / "akinola.yaml")
    assert cache.cached_path(posed) == cache.plane_path(posed) != cache.line_path(posed)
    assert cache.plane_path(posed).name.startswith("plane-") and cache.line_path(posed).name.startswith("tpose-")
