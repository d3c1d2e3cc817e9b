"""Grasp synthesis and yaw prediction against analytic oracles (pure: no PyBullet)."""

import math

import numpy as np
import pytest

from dgrasp.planning.grasp import FINGER_REACH, Grasp, Ungraspable, start_yaw, synthesize, too_heavy
from dgrasp.predict.yaw import YawOffset
from dgrasp.spec import ExperimentSpec, SpecError, with_overrides


def box(dx, dy, dz, yaw=0.0):
    corners = np.array([[sx * dx, sy * dy, sz * dz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) / 2
    c, s = math.cos(yaw), math.sin(yaw)
    return corners @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T


def same_direction(a, b):
    return abs(math.remainder(a - b, math.pi)) < 1e-9


@pytest.mark.parametrize("yaw", [0.0, 0.5, -1.2])
def test_a_cuboid_closes_across_its_narrow_side(yaw):
    g = synthesize(box(0.03, 0.06, 0.05, yaw), opening=0.08)
    assert isinstance(g, Grasp)
    assert g.width == pytest.approx(0.03, abs=1e-12)
    assert same_direction(g.angle, yaw)  # the x edge (3 cm) turned by yaw
    assert g.half == pytest.approx((0.03, 0.015))
    assert g.z == pytest.approx(0.025) and g.height == pytest.approx(0.05)


def test_a_cuboid_too_wide_one_way_closes_the_other():
    g = synthesize(box(0.09, 0.05, 0.05), opening=0.08)
    assert g.width == pytest.approx(0.05) and same_direction(g.angle, math.pi / 2)


def test_a_cylinder_is_as_wide_as_its_diameter():
    a = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    ring = np.c_[0.025 * np.cos(a), 0.025 * np.sin(a)]
    v = np.concatenate([np.c_[ring, np.full(64, z)] for z in (-0.04, 0.04)])
    g = synthesize(v, opening=0.08)
    assert 0.05 * math.cos(math.pi / 64) - 1e-12 <= g.width <= 0.05
    assert g.z == pytest.approx(0.04)  # half of 8 cm: within the fingers' reach of the top


def test_a_tall_object_is_grasped_within_the_fingers_reach_of_its_top():
    g = synthesize(box(0.03, 0.03, 0.12), opening=0.08)
    assert g.z == pytest.approx(0.12 - FINGER_REACH)


def test_the_width_is_about_the_grasp_point():
    """An object off its body origin needs the opening on its far side too: the width is twice the farthest extent."""
    g = synthesize(box(0.03, 0.03, 0.05) + np.array([0.01, 0.0, 0.0]), opening=0.08)
    assert g.width == pytest.approx(0.03)  # along y: centred; along x it would be 2 × 0.025
    assert same_direction(g.angle, math.pi / 2)


def test_what_fits_no_opening_is_ungraspable():
    out = synthesize(box(0.07, 0.07, 0.05), opening=0.08)
    assert isinstance(out, Ungraspable) and "exceeds the opening" in out.detail
    assert isinstance(synthesize(box(0.07, 0.07, 0.05), opening=0.08, clearance=0.0), Grasp)


def test_too_heavy_for_the_grip():
    assert too_heavy(0.1, 0.8, 30.0) == ""
    assert "weight" in too_heavy(5.0, 0.3, 10.0)


@pytest.mark.parametrize("heading", [0.0, math.pi / 2, -2.0, 3.0])
def test_an_object_is_laid_with_its_grasp_across_the_motion(heading):
    g = synthesize(box(0.03, 0.06, 0.05, 0.3), opening=0.08)
    psi = start_yaw(heading, g)
    assert -math.pi / 2 <= psi < math.pi / 2
    assert same_direction(psi + g.yaw_offset, heading)  # grasp yaw = heading: fingers close across the motion


def circle(t, omega=0.8, r=0.2):
    t = np.asarray(t, dtype=float)
    return np.c_[r * np.cos(omega * t), r * np.sin(omega * t)]


@pytest.mark.parametrize("phi", [0.0, 0.4, 3.0, -1.5])
def test_the_yaw_offset_of_an_object_turning_with_a_turntable(phi):
    """On a circle the object's yaw turns with the heading: yaw + grasp offset − heading is the constant phi
    (modulo π), recovered exactly from noise-free yaws that wrap round."""
    grasp_offset = -math.pi / 2
    est = YawOffset(grasp_offset)
    for t in np.arange(0.0, 3.0, 0.1):
        heading = 0.8 * t + math.pi / 2
        est.update(t, math.remainder(heading + phi - grasp_offset, 2 * math.pi))
    assert math.remainder(est.estimate(circle) - phi, math.pi) == pytest.approx(0.0, abs=1e-6)


def test_no_yaw_seen_means_no_offset():
    est = YawOffset(0.0)
    est.update(0.0, float("nan"))
    assert est.estimate(circle) == 0.0
    with pytest.raises(ValueError, match="window"):
        YawOffset(0.0, window=0)


@pytest.mark.parametrize(
    "sets, fragment",
    [
        (["object.shape=cuboid"], "object.dims: required"),
        (["object.radius=0.02"], "object.radius: not a key of object.shape cube"),
        pytest.param(  # a mesh name is looked up in pybullet_data's folder too
            ["object.shape=mesh", "object.urdf=no_such.urdf"], "object.urdf: no such file", marks=pytest.mark.sim
        ),
        (["object.shape=random_urdf"], "object.index: required"),
        (["object.shape=random_urdf", "object.index=1000"], "object.index"),
    ],
)
def test_object_keys_are_checked_by_shape(sets, fragment):
    with pytest.raises(SpecError, match=fragment):
        with_overrides(ExperimentSpec(), sets)


def test_the_long_axis_of_a_footprint():
    from dgrasp.planning.grasp import principal_axis

    u, v = np.meshgrid(np.linspace(-0.03, 0.03, 13), np.linspace(-0.015, 0.015, 7))
    for yaw in (0.0, 0.7, 2.5):
        c, s = math.cos(yaw), math.sin(yaw)
        p = np.c_[u.ravel() * c - v.ravel() * s, u.ravel() * s + v.ravel() * c]
        assert same_direction(principal_axis(p), yaw)
    assert math.isnan(principal_axis(np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * 0.02))
    assert synthesize(box(0.03, 0.06, 0.05), 0.08).axis == pytest.approx(math.pi / 2)


def test_the_results_readme_has_a_row_per_object_setting(tmp_path):
    import pandas as pd

    from dgrasp.report.catalog.object_rows import objects_section
    from dgrasp.report.catalog.sources import Source

    summary = pd.DataFrame(
        [
            {"object.index": 81, "path": "linear", "speed": 0.2, "trials": 4, "successes": 4, "failures": ""},
            {
                "object.index": 705,
                "path": "linear",
                "speed": 0.2,
                "trials": 4,
                "successes": 0,
                "failures": "ungraspable: 4",
            },
        ]
    )
    trials = pd.DataFrame({"object.index": [81, 81, 705], "yaw_error": [1.0, 2.0, float("nan")]})
    spec = {"object": {"shape": "random_urdf", "index": 81, "scale": 0.6}}
    cube = Source(tmp_path, "cube", summary=summary, spec={"object": {"shape": "cube"}})
    text = objects_section([Source(tmp_path, "objects/random", trials=trials, summary=summary, spec=spec), cube])
    assert "| random_urdf 081 × 0.6 | linear | 0.2 | intercept | 4/4 | [0.51, 1.00] | 1.5 |" in text
    assert "| random_urdf 705 × 0.6 | linear | 0.2 | intercept | ungraspable |" in text
    assert "| cube" not in text


def test_the_pads_touch_where_the_material_is():
    """Two 5 × 2 cm blocks 6 cm apart along y, joined by a 1 cm bar: closing along x (the only direction that fits),
    the pads first touch the bar, 1 cm apart; without the bar they would close on nothing."""
    from dgrasp.planning.grasp import grip_width

    blocks = [box(0.05, 0.02, 0.03) + np.array([0.0, y, 0.0]) for y in (-0.03, 0.03)]
    bar = box(0.01, 0.04, 0.03)
    g = synthesize(np.concatenate([*blocks, bar]), opening=0.08, parts=[*blocks, bar])
    assert same_direction(g.angle, 0.0) and g.width == pytest.approx(0.05) and g.grip == pytest.approx(0.01)
    assert grip_width([box(0.03, 0.06, 0.05)], 0.0, 0.0) == pytest.approx(0.03)

    out = synthesize(np.concatenate(blocks), opening=0.08, parts=blocks)
    assert isinstance(out, Ungraspable) and "finger pads" in out.detail


def test_the_grip_is_the_material_between_the_fingers_faces_not_below_their_tips():
    """A square pyramid 5.6 cm across its base, 4 cm high: with the grasp frame 3.12 cm up the fingertips reach
    FINGER.below lower, 2 cm up, where it is 2.8 cm across; its base passes beneath them."""
    from dgrasp.planning.grasp import grip_width
    from dgrasp.planning.hold import FINGER

    pyramid = np.array([[x, y, 0.0] for x in (-0.028, 0.028) for y in (-0.028, 0.028)] + [[0.0, 0.0, 0.04]])
    assert grip_width([pyramid], 0.0, 0.02 + FINGER.below) == pytest.approx(0.028)
    assert grip_width([pyramid], 0.0, FINGER.below) == pytest.approx(0.056)


def test_a_direction_without_a_waist_is_preferred():
    """A 3 × 5 cm block with fins out to ±2.2 cm along x, 2 cm off its centre line: closing along x (4.4 cm) the
    pads would meet the block only 1.4 cm inside the fins, so the even 5 cm along y is chosen."""
    core = box(0.03, 0.05, 0.03)
    fins = [box(0.044, 0.004, 0.03) + np.array([0.0, y, 0.0]) for y in (-0.02, 0.02)]
    g = synthesize(np.concatenate([core, *fins]), opening=0.08, parts=[core, *fins])
    assert same_direction(g.angle, math.pi / 2)
    assert g.width == pytest.approx(0.05) and g.grip == pytest.approx(0.05)
