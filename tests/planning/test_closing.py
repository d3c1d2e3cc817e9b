"""When a waiting hand closes on a passing object (dgrasp/closing.py) and the sweep it is timed by (grasp.sweep_reach):
analytic cases, and a brute-force simulation of the closing pads over the moving profile as the oracle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dgrasp.planning.closing import CloseSchedule, centre_need, close_schedule
from dgrasp.planning.grasp import SWEEP_STEP, sweep_reach
from dgrasp.planning.hold import FINGER

OPENING, VELOCITY, SPEED = 0.08, 0.1, 0.2  # m, m/s (both fingers), m/s: the Panda's gripper, a belt at 0.2 m/s


def box(x0, x1, y0, y1, z0=0.0, z1=0.05) -> np.ndarray:
    """A box piece's vertices (m): closing along x (angle 0), the motion along y."""
    return np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)])


def tee() -> list[np.ndarray]:
    """A T: a 2 cm bar along the motion (y from −2 to +4 cm) with a 5.6 cm crossbar at y ≈ −2.5 cm, its −s side."""
    return [box(-0.01, 0.01, -0.02, 0.04), box(-0.028, 0.028, -0.031, -0.019)]


def brute_first_touch(sweep, speed, leading, start, dt=2e-5):
    """When (s before the arrival) fingers that start closing at `start` first touch material, on a fine time grid:
    at time τ the pads are `gap` apart over the object's s = leading·speed·τ (−inf: never)."""
    s, reach = np.array(sweep).T
    taus = np.arange(start, -1.0, -dt)
    at = leading * speed * taus
    i = np.clip(np.rint((at - s[0]) / SWEEP_STEP).astype(int), 0, len(s) - 1)
    gap = OPENING - VELOCITY * (start - taus)
    hit = (np.abs(s[i] - at) <= SWEEP_STEP / 2 + 1e-12) & (reach[i] > 0) & (gap <= 2 * reach[i])
    return float(taus[np.argmax(hit)]) if hit.any() else -math.inf


def test_a_box_has_a_flat_sweep_and_closes_by_its_width():
    sweep = sweep_reach([box(-0.015, 0.015, -0.03, 0.03)], 0.0, z_low=0.01)
    s, reach = np.array(sweep).T
    assert s[len(s) // 2] == 0.0 and np.allclose(s, -s[::-1])
    inside = np.abs(s) <= 0.03 + FINGER.half_width + 1e-9
    assert np.allclose(reach[inside], 0.015) and np.all(reach[~inside] == 0.0)
    for leading in (1, -1, 0):
        schedule = close_schedule(sweep, SPEED, leading, OPENING, VELOCITY)
        assert schedule.lead == pytest.approx((OPENING - 0.03) / VELOCITY, abs=1e-12)
        assert schedule.contact == pytest.approx(0.0, abs=1e-12)


def test_material_off_the_closing_line_is_timed_by_its_span():
    """A 3 cm box lying 1 cm off the closing line (from −0.5 to +2.5 cm across it): the pads hold it at a 3 cm gap
    (the first pushes it across to the other), so its sweep and close are those of the centred box, not of one
    5 cm wide (timed by its farther side, 2.5 cm, the near pad of a waiting hand met random_urdf 136 only after it
    had gone on)."""
    centred = sweep_reach([box(-0.015, 0.015, -0.03, 0.03)], 0.0, z_low=0.01)
    off = sweep_reach([box(-0.005, 0.025, -0.03, 0.03)], 0.0, z_low=0.01)
    assert np.allclose(np.array(off), np.array(centred))
    assert close_schedule(off, SPEED, 1, OPENING, VELOCITY) == close_schedule(centred, SPEED, 1, OPENING, VELOCITY)


def test_the_span_covers_every_piece_across_the_line():
    """Two pieces on either side of the closing line, 1 cm and 2 cm out, with a gap between: a span of 3 cm, and a
    piece on one side only (from 1 to 2 cm) spans 1 cm."""
    parts = [box(-0.01, -0.005, -0.01, 0.01), box(0.015, 0.02, -0.01, 0.01)]
    assert max(r for _, r in sweep_reach(parts, 0.0, z_low=0.01)) == pytest.approx(0.015)
    assert max(r for _, r in sweep_reach([box(0.01, 0.02, -0.01, 0.01)], 0.0, z_low=0.01)) == pytest.approx(0.005)


def test_pieces_below_the_fingertips_pass_beneath():
    parts = [box(-0.01, 0.01, -0.04, 0.04, 0.0, 0.06), box(-0.028, 0.028, -0.045, -0.035, 0.0, 0.01)]
    assert max(r for _, r in sweep_reach(parts, 0.0, z_low=0.02)) == pytest.approx(0.01)
    assert max(r for _, r in sweep_reach(parts, 0.0, z_low=0.005)) == pytest.approx(0.028)


def test_a_piece_that_rises_past_the_fingertips_is_swept_only_above_them():
    """A square pyramid 5.6 cm across its base and 4 cm high rises above fingertips 2 cm up, where it is only 2.8 cm
    across: the fingers meet that, not its base (random_urdf 463: timed by a base that passes beneath them, the
    waiting hand expected material 5.6 mm wider than what the fingers reached and lifted before touching it)."""
    pyramid = [np.array([[x, y, 0.0] for x in (-0.028, 0.028) for y in (-0.028, 0.028)] + [[0.0, 0.0, 0.04]])]
    assert max(r for _, r in sweep_reach(pyramid, 0.0, z_low=0.02)) == pytest.approx(0.014)
    assert max(r for _, r in sweep_reach(pyramid, 0.0, z_low=0.0)) == pytest.approx(0.028)


def test_a_trailing_crossbar_lets_the_fingers_reach_the_bar_at_the_arrival():
    sweep = sweep_reach(tee(), 0.0, z_low=0.01)
    schedule = close_schedule(sweep, SPEED, +1, OPENING, VELOCITY)  # +s leads: the bar first, the crossbar last
    assert schedule.lead == pytest.approx((OPENING - 0.02) / VELOCITY, abs=1e-9)  # to the bar's 2 cm
    assert schedule.contact == pytest.approx(0.0, abs=1e-9)


def test_a_leading_crossbar_is_held_where_it_trails_off_just_before_the_arrival():
    sweep = sweep_reach(tee(), 0.0, z_low=0.01)
    schedule = close_schedule(sweep, SPEED, -1, OPENING, VELOCITY)  # −s leads: the crossbar first
    # the oracle: that start's first touch is where the schedule says
    assert brute_first_touch(sweep, SPEED, -1, schedule.lead) == pytest.approx(-schedule.contact, abs=2e-4)
    # the pads close to the crossbar's 5.6 cm as its trailing edge passes them, 1 cm ahead of the grasp point
    assert schedule.duration == pytest.approx((OPENING - 0.056) / VELOCITY, abs=1e-9)
    assert -schedule.contact * SPEED == pytest.approx(0.019 - FINGER.half_width, abs=SWEEP_STEP)
    # timed for the bar at the arrival, they would meet the crossbar's middle, further ahead
    assert brute_first_touch(sweep, SPEED, -1, (OPENING - 0.02) / VELOCITY) > -schedule.contact + 0.02


def test_not_knowing_which_side_leads_takes_the_worse():
    sweep = sweep_reach(tee(), 0.0, z_low=0.01)
    either = close_schedule(sweep, SPEED, 0, OPENING, VELOCITY)
    s, reach = np.array(sweep).T
    mirrored = tuple(zip(s.tolist(), np.maximum(reach, reach[::-1]).tolist(), strict=True))
    assert either == close_schedule(mirrored, SPEED, 1, OPENING, VELOCITY)


@pytest.mark.parametrize("seed", range(6))
def test_the_schedule_touches_where_the_brute_force_oracle_does(seed):
    rng = np.random.default_rng(seed)
    parts = [
        box(-w, w, y, y + length)
        for w, y, length in zip(
            rng.uniform(0.005, 0.03, 4), rng.uniform(-0.04, 0.02, 4), rng.uniform(0.005, 0.03, 4), strict=True
        )
    ]
    sweep = sweep_reach(parts, 0.0, z_low=0.01)
    for leading in (1, -1):
        schedule = close_schedule(sweep, SPEED, leading, OPENING, VELOCITY)
        if schedule is None:
            continue
        assert isinstance(schedule, CloseSchedule)
        assert brute_first_touch(sweep, SPEED, leading, schedule.lead) == pytest.approx(-schedule.contact, abs=2e-4)


def test_no_material_no_schedule():
    assert close_schedule(((-0.001, 0.0), (0.0, 0.0), (0.001, 0.0)), SPEED, 1, OPENING, VELOCITY) is None


def test_every_start_that_can_touch_first_is_tried():
    """A 6.8 mm stem at the grasp point behind a 6 cm block that leads, at 0.5 m/s: the start nearest the arrival
    lies further than 0.4 s from the one that meets the stem at the arrival (a window that stopped there ended on
    the block's leading edge, 6.8 cm ahead)."""
    parts = [box(-0.0034, 0.0034, -0.03, 0.01), box(-0.03, 0.03, 0.01, 0.05)]
    sweep = sweep_reach(parts, 0.0, z_low=0.01)
    schedule = close_schedule(sweep, 0.5, 1, OPENING, VELOCITY)
    assert brute_first_touch(sweep, 0.5, 1, schedule.lead) == pytest.approx(-schedule.contact, abs=2e-4)
    assert abs(schedule.contact) * 0.5 < 0.02


def test_an_object_that_does_not_pass_has_no_schedule():
    sweep = sweep_reach([box(-0.015, 0.015, -0.03, 0.03)], 0.0, z_low=0.01)
    assert close_schedule(sweep, 0.0, 1, OPENING, VELOCITY) is None


def test_the_leading_side_is_judged_at_the_observed_yaws_own_time():
    """On a turntable the object turns with its heading: its latest yaw and the heading at that time tell which side
    leads; the heading at the arrival, a second later, does not."""
    from types import SimpleNamespace

    from dgrasp.controllers import make_controller
    from dgrasp.controllers.interface import Observation, StepResult
    from dgrasp.predict.frame import RobotFrame
    from dgrasp.predict.yaw import YawOffset
    from dgrasp.spec import load_spec
    from tests.conftest import EXPERIMENTS

    controller = make_controller(load_spec(EXPERIMENTS / "circular.yaml"))
    r, omega, t_seen = 0.2, 1.5, 2.0  # m, rad/s, s: 0.3 m/s on the circle

    def predict(ts):
        ts = np.atleast_1d(ts)
        return r * np.stack([np.cos(omega * ts), np.sin(omega * ts)], axis=1)

    controller.predictor = RobotFrame(SimpleNamespace(predict=predict))  # a fixed base: the prediction itself
    controller.grasp = SimpleNamespace(angle=0.3)
    for side in (1, -1):  # the object's +s axis along the motion, or against it
        heading = omega * t_seen + np.pi / 2
        controller.yaws = YawOffset(0.0)
        yaw = heading - controller.grasp.angle - np.pi / 2 + (0 if side > 0 else np.pi)
        seen = Observation(t_seen, 0.0, 0.0, t_seen, yaw, yaw_period=2 * np.pi)  # ground truth tells the ends apart
        controller.observe_yaws(StepResult(t_seen, (seen,)))
        assert controller._leading() == side
    controller.observe_yaws(StepResult(t_seen, (Observation(t_seen, 0.0, 0.0, t_seen, yaw, yaw_period=np.pi),)))
    assert controller._leading() == 0  # a yaw known modulo a half turn cannot tell which side leads


def _mismatch_at_first_touch(width, velocity, yaw_rate, yaw_error, lag) -> float:
    """Brute force (0.1 ms steps): a square footprint turning at yaw_rate, aligned with the pads at its arrival
    but for yaw_error; pads closing at velocity that reach its width lag s after the arrival. The angle (degrees) by
    which it is askew of the pads where their opening first meets its extent across the closing line."""
    t = np.arange(-0.3, 0.2, 1e-4)  # s from the arrival
    angle = yaw_rate * t + yaw_error
    extent = width * (np.abs(np.cos(angle)) + np.abs(np.sin(angle)))
    first = int(np.argmax(width + velocity * (lag - t) <= extent))
    return abs(math.degrees(math.remainder(angle[first], math.pi / 2)))


@pytest.mark.parametrize("yaw_rate", [1.33, 2.0])  # the turntable at 0.2 and 0.3 m/s (radius 0.15 m)
def test_a_close_on_a_turning_cube_touches_it_square_for_small_yaw_errors(yaw_rate):
    """A 5 cm cube turning at 2 rad/s grows across the closing line as fast as the pads close: timed to reach its
    width at the arrival, 3° of yaw error has them meet it 17° askew (the intercept controller's drops on the
    turntable at 0.3 m/s, 21° askew); closing turning_lag later, within the 3° themselves."""
    from dgrasp.planning.closing import YAW_MARGIN, turning_lag

    width, velocity = 0.05, 0.1
    lag = turning_lag(width, velocity, yaw_rate)
    errors = np.linspace(-YAW_MARGIN, YAW_MARGIN, 13)
    late = max(_mismatch_at_first_touch(width, velocity, yaw_rate, e, lag) for e in errors)
    on_time = max(_mismatch_at_first_touch(width, velocity, yaw_rate, e, 0.0) for e in errors)
    assert late <= math.degrees(YAW_MARGIN) + 0.1
    assert on_time > (10.0 if yaw_rate == 2.0 else 5.0)
    assert turning_lag(width, velocity, 0.0) == 0.0  # a belt does not turn the cube: the close as ever


@pytest.mark.sim
def test_the_intercept_controller_grasps_a_cube_it_dropped_on_the_turntable():
    """Trial 18 of the circle at 0.3 m/s (seed 0): closed on time, the pads met the turning cube 21° askew and it
    slipped out during the lift; closed turning_lag later, it is grasped."""
    from dgrasp.spec import load_spec
    from dgrasp.trial.run import run_trial
    from tests.conftest import EXPERIMENTS

    result = run_trial(load_spec(EXPERIMENTS / "circular.yaml", ["path.speed=0.3"]), 18)
    assert result.success and result.yaw_error < 3.0


def test_lobes_beside_the_fingers_leave_the_grip_and_the_close_to_the_waist_between_them():
    """An H seen from above: a 2 cm waist across the closing line, 1.8 cm along the motion, between two 5.5 cm lobes
    that start 9 mm off the closing line. The Panda finger's face (16 mm of its chamfered 21 mm hull) passes between
    the lobes and meets the waist: timed by the lobes (a 21 or 29 mm face), the fingers of both controllers lifted
    before they touched it and dropped it (random_urdfs with such lobes, 0/10)."""
    from dgrasp.planning.grasp import grip_width

    h = [box(-0.01, 0.01, -0.009, 0.009), box(-0.0275, 0.0275, 0.009, 0.03), box(-0.0275, 0.0275, -0.03, -0.009)]
    assert FINGER.half_width < 0.009
    assert grip_width(h, 0.0, 0.02) == pytest.approx(0.02)
    s, reach = np.array(sweep_reach(h, 0.0, z_low=0.01)).T
    assert reach[np.argmin(np.abs(s))] == pytest.approx(0.01)
    assert reach[np.abs(s) >= 0.009 + FINGER.half_width] == pytest.approx(0.0275)


def test_the_close_a_waiting_hand_keeps_time_for_is_on_the_span_at_the_point():
    """A 3 cm box 1 cm off the closing line: the pads close on it at a 3 cm gap (its grip, the farther side's reach,
    is 5 cm), and the box's schedule starts that close at the arrival; nothing to close on without a sweep."""
    sweep = sweep_reach([box(-0.005, 0.025, -0.03, 0.03)], 0.0, z_low=0.01)
    assert centre_need(sweep) == pytest.approx(0.03)
    assert close_schedule(sweep, SPEED, 1, OPENING, VELOCITY).lead == pytest.approx((OPENING - 0.03) / VELOCITY)
    assert centre_need(()) == 0.0
