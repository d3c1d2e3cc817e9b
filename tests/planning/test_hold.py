"""Whether a grasp's pads hold (dgrasp/planning/hold.py) against analytic oracles: a box squeezed across its faces,
a wedge whose slanted face lies outside the friction cone, and gravity's torque about the contact line of a box
whose centre of mass is off it (pure: no PyBullet)."""

import math

import numpy as np
import pytest

from dgrasp.planning.grasp import Grasp, Load, Ungraspable, synthesize
from dgrasp.planning.hold import CONE_SAFETY, LIFT_SAFETY, MIN_PATCH, TORQUE_SAFETY, G, hold, pieces_of

MU, FORCE = 0.8, 30.0


def box(dx, dy, dz, centre=(0.0, 0.0, 0.0)):
    corners = np.array([[sx * dx, sy * dy, sz * dz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) / 2
    return corners + np.asarray(centre)


def wedge(slant_deg, half_x=0.015, depth=0.05, height=0.02):
    """A prism along y whose section in x–z has a vertical −x face and a +x face leaning in by `slant_deg` from
    vertical toward the top (its outward normal raised by slant_deg above the horizontal), centred on the origin."""
    top = half_x - height * math.tan(math.radians(slant_deg))
    section = [(-half_x, -height / 2), (half_x, -height / 2), (top, height / 2), (-half_x, height / 2)]
    return np.array([[x, y, z] for x, z in section for y in (-depth / 2, depth / 2)])


def test_a_box_squeezed_across_its_faces_is_antipodal_with_the_whole_pad_touching():
    h = hold(pieces_of([box(0.03, 0.06, 0.05)]), 0.0, 0.0, mass=0.1, friction=MU, force=FORCE)
    assert h.holds and h.reason == ""
    for contact, side in zip(h.contacts, (1, -1), strict=True):
        assert contact.cone == pytest.approx(0.0, abs=1e-9) and contact.coverage == 1.0
        assert contact.depth == pytest.approx(0.015) and contact.normal == pytest.approx([side, 0.0, 0.0])
    assert h.lift == pytest.approx(2 * MU * FORCE)  # both pads: F tan(atan μ) = μ F
    assert h.torque == pytest.approx(0.0, abs=1e-12)


def test_a_box_closed_on_its_vertical_edges_touches_the_pads_flat_faces():
    """Closing along the diagonal the pads meet the box's vertical edges inside their outline: the contact normal
    is the pad's (a point of the box, not a face, touches it)."""
    h = hold(pieces_of([box(0.03, 0.03, 0.05)]), math.pi / 4, 0.0, 0.1, MU, FORCE)
    assert all(c.cone == pytest.approx(0.0, abs=1e-9) for c in h.contacts)
    assert h.contacts[0].depth == pytest.approx(0.015 * math.sqrt(2))


@pytest.mark.parametrize("slant", [10.0, 50.0])
def test_a_slanted_face_holds_inside_the_friction_cone_and_not_outside(slant):
    """The pad on the wedge's +x side presses its slanted face with its lower edge: the contact normal is the face's,
    raised by `slant`; the friction cone's half angle is atan 0.8 = 38.7°, so 10° holds (its lift F tan(φ − 10°))
    and 50° pushes the wedge out of the grip."""
    h = hold(pieces_of([wedge(slant)]), 0.0, 0.0, 0.1, MU, FORCE)
    assert math.degrees(h.contacts[0].cone) == pytest.approx(slant, abs=1e-6)
    assert h.contacts[0].normal[2] == pytest.approx(math.sin(math.radians(slant)))
    phi = math.atan(MU)
    assert h.lift == pytest.approx(FORCE * math.tan(phi - math.radians(slant)) + FORCE * MU)
    assert h.holds == (math.radians(slant) < CONE_SAFETY * phi)
    if not h.holds:
        assert "friction cone" in h.reason


def test_gravity_about_the_contact_line_of_a_centre_of_mass_off_it():
    """A bar 4 mm high along y from 6 mm to 10 cm off the closing line (the centre of mass, the origin, lies beside
    it): the pads touch it only at their outline's corner 8 mm across, so the contact line runs 8 mm from the
    centre of mass and gravity turns the object about it with m g × 8 mm; a point contact resists μ F MIN_PATCH."""
    pieces = pieces_of([box(0.03, 0.094, 0.004, centre=(0.0, 0.053, 0.0))])
    light, heavy = (hold(pieces, 0.0, 0.0, m, MU, FORCE) for m in (0.1, 1.0))
    assert light.torque == pytest.approx(0.1 * G * 0.008) and heavy.torque == pytest.approx(1.0 * G * 0.008)
    assert all(c.radius == 0.0 and c.point[1] == pytest.approx(0.008) for c in light.contacts)
    resist = 2 * MU * FORCE * MIN_PATCH
    assert light.holds and light.margin == pytest.approx(1 - TORQUE_SAFETY * light.torque / resist)
    assert not heavy.holds and "torque" in heavy.reason
    centred = hold(pieces_of([box(0.03, 0.10, 0.004)]), 0.0, 0.0, 1.0, MU, FORCE)
    assert centred.holds and centred.torque == pytest.approx(0.0, abs=1e-12)  # the same bar across the line


def test_a_pad_that_meets_nothing_does_not_hold():
    h = hold(pieces_of([box(0.03, 0.03, 0.02, centre=(0.0, 0.0, 0.05))]), 0.0, 0.0, 0.1, MU, FORCE)
    assert not h.holds and "meets no material" in h.reason


def test_too_heavy_for_the_lift():
    h = hold(pieces_of([box(0.03, 0.06, 0.05)]), 0.0, 0.0, 4.0, MU, FORCE)
    assert not h.holds and "weight" in h.reason and 2 * MU * FORCE < LIFT_SAFETY * 4.0 * G


def test_synthesis_closes_across_the_vertical_faces_of_a_wedge_not_its_narrow_slanted_side():
    """The 50° wedge is narrowest along x (3 cm), but the slanted face squeezes it out: ranked by hold, the grasp
    closes along y (5 cm, vertical faces); the width rule alone closes along x."""
    v = wedge(50.0)
    load = Load(0.1, MU, FORCE)
    by_width = synthesize(v, opening=0.08)
    by_hold = synthesize(v, opening=0.08, parts=[v], load=load)
    assert isinstance(by_width, Grasp) and abs(math.remainder(by_width.angle, math.pi)) < 1e-9
    assert isinstance(by_hold, Grasp) and abs(math.remainder(by_hold.angle - math.pi / 2, math.pi)) < 1e-9
    assert by_hold.hold > 0


def test_an_object_no_direction_holds_is_ungraspable_with_the_reason():
    """A pyramid 5 cm square and 2 cm high: its sides lean in by atan(2.5 / 2) = 51° from vertical, so every
    closing direction's pads press a slanted face with their lower edges."""
    v = np.array([[x, y, -0.01] for x in (-0.025, 0.025) for y in (-0.025, 0.025)] + [[0.0, 0.0, 0.01]])
    out = synthesize(v, opening=0.08, parts=[v], load=Load(0.1, MU, FORCE))
    assert isinstance(out, Ungraspable) and "0.00 N upward" in out.detail  # F tan(38.7° − 51°) < 0 a pad
    assert isinstance(synthesize(v, opening=0.08), Grasp)  # the width rule alone would try it


def test_the_box_keeps_its_narrow_side_when_ranked_by_hold():
    v = box(0.03, 0.06, 0.05)
    g = synthesize(v, opening=0.08, parts=[v], load=Load(0.1, MU, FORCE))
    assert isinstance(g, Grasp) and abs(math.remainder(g.angle, math.pi)) < 1e-9 and g.width == pytest.approx(0.03)
