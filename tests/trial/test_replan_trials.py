"""Re-planning after commitment: when the committed plan breaks (pure, on exact predictions), and a trial whose
belt speeds up after the commitment that re-plans and is caught, where the paper's wait-and-close misses (sim)."""

import math

import numpy as np
import pytest

from dgrasp.controllers.replan import drift, lateral_tolerance
from dgrasp.spec import ExperimentSpec, load_spec
from tests.conftest import EXPERIMENTS


def belt(speed, x=0.6, y0=0.7):
    return lambda ts: np.stack([np.full(np.shape(ts), x), y0 - speed * np.asarray(ts, dtype=float)], axis=-1)


def test_a_plan_holds_while_the_object_comes_as_predicted():
    seen = drift(belt(0.1), (0.6, 0.45), 2.5, ready=2.1, t_gripper=0.3, tolerance=0.011, slack=0.05)
    assert seen.broken == "" and seen.t_arrive == pytest.approx(2.5, abs=1e-6)


def test_an_object_that_speeds_up_arrives_before_the_gripper_is_down():
    seen = drift(belt(0.3), (0.6, 0.45), 2.5, ready=2.1, t_gripper=0.3, tolerance=0.011, slack=0.05)
    assert seen.t_arrive == pytest.approx(0.25 / 0.3, abs=1e-3)
    assert "before the gripper can close" in seen.broken
    small = drift(belt(0.1), (0.6, 0.45), 2.5, ready=2.23, t_gripper=0.3, tolerance=0.011, slack=0.05)
    assert small.broken == ""  # 0.03 s late to close is within the slack: no reason to re-plan


def test_a_path_that_moved_sideways_passes_beside_the_fingers():
    seen = drift(belt(0.1, x=0.62), (0.6, 0.45), 2.5, ready=2.1, t_gripper=0.3, tolerance=0.011, slack=0.05)
    assert "passes 20 mm from the grasp point" in seen.broken


def test_an_object_that_stopped_is_waited_for():
    stopped = lambda ts: np.tile([0.6, 0.55], (np.size(ts), 1))  # noqa: E731
    seen = drift(stopped, (0.6, 0.45), 2.5, ready=2.1, t_gripper=0.3, tolerance=0.011, slack=0.05)
    assert "passes 100 mm" in seen.broken  # it never reaches the point within the search: the plan is broken


def test_the_lateral_tolerance_is_within_the_fingers_slack():
    spec = ExperimentSpec()
    assert 0 < lateral_tolerance(spec) < (spec.gripper.max_opening - spec.object.size) / 2


@pytest.mark.sim
def test_a_belt_that_speeds_up_after_commitment_is_caught_by_a_replan():
    """Trial 0 of experiments/profiles.yaml: committed at 0.66 s for y = 0.48 at 2.25 s, the belt steps from 0.1 to
    0.3 m/s at 1.43 s and the object would pass before the gripper is down. With re-planning the controller picks
    a point downstream from the hover pose and holds the object; without, the fingers close behind it."""
    from dgrasp.trial.run import run_trial

    replan = load_spec(EXPERIMENTS / "profiles.yaml", ["predictor.detector=cusum"])
    paper = load_spec(EXPERIMENTS / "profiles.yaml", ["predictor.detector=cusum", "planner.max_replans=0"])
    ok, missed = run_trial(replan, 0), run_trial(paper, 0)
    assert ok.success and ok.replans >= 1, ok.detail
    assert not missed.success and missed.failure_reason == "missed" and missed.replans == 0
    for row in (ok, missed):
        assert 0.3 <= row.t_change <= 1.5
        assert 0 < row.t_change_detected - row.t_change < 0.1 and row.detections == 1
        assert math.isnan(row.pose_distance)
    assert ok.plans > missed.plans
    assert ok.compute_charged_s > missed.compute_charged_s  # the re-plan's IK and pass were charged


@pytest.mark.sim
def test_the_tracking_controller_follows_the_same_step_and_detects_it():
    """The same trial with the tracking controller: the belt (moving the object by contact only) steps from 0.1
    to 0.3 m/s after it has chosen its meeting point; it re-aims as the prediction moves and grasps on the move,
    its local fit restarted by the detector."""
    from dgrasp.trial.run import run_trial

    row = run_trial(load_spec(EXPERIMENTS / "profiles.yaml", ["predictor.detector=cusum", "controller.type=track"]), 0)
    assert row.success, row.detail
    assert row.t_converged < row.t_change < row.t_intercept  # committed before the change
    assert 0 < row.t_change_detected - row.t_change < 0.1 and row.detections == 1
    assert row.replans >= 1


def test_an_object_that_arrives_early_and_rests_at_the_point_is_waited_for():
    """A base that brakes to rest brings the object to the grasp point early, and it stays there: no re-plan."""
    rests = lambda ts: np.stack([np.full(np.shape(ts), 0.6), 0.45 + 0.1 * np.clip(1.0 - np.asarray(ts), 0, None)], -1)  # noqa: E731
    seen = drift(rests, (0.6, 0.45), 2.5, ready=2.1, t_gripper=0.3, tolerance=0.011, slack=0.05)
    assert seen.broken == "" and seen.t_arrive < 1.0
    passing = belt(0.1, y0=0.55)  # arrives at 1.0 s too, but moves on: broken as before
    assert "before the gripper can close" in drift(passing, (0.6, 0.45), 2.5, 2.1, 0.3, 0.011, 0.05).broken


@pytest.mark.sim
def test_a_plan_given_up_and_never_replaced_says_so():
    """Without the change detector the fit of trial 0 never forgets the slow belt: the committed plan is given up
    when the object would come before the gripper is down, no new plan converges, and the object leaves the table.
    That is `plan_abandoned`, not `no_feasible_intercept` (a plan was found) nor `missed` (nothing closed)."""
    from dgrasp.trial.run import run_trial

    row = run_trial(load_spec(EXPERIMENTS / "profiles.yaml", ["predictor.detector=off"]), 0)
    assert not row.success and row.failure_reason == "plan_abandoned", row.detail
    assert "after the plan was given up" in row.detail and row.plans >= 1 and not math.isnan(row.t_converged)


def test_a_path_beside_the_point_is_a_sideways_drift_and_an_early_one_is_not():
    beside = drift(belt(0.1, x=0.62), (0.6, 0.45), 2.5, ready=2.1, t_gripper=0.3, tolerance=0.011, slack=0.05)
    early = drift(belt(0.3), (0.6, 0.45), 2.5, ready=2.1, t_gripper=0.3, tolerance=0.011, slack=0.05)
    assert beside.sideways and beside.crossing == pytest.approx((0.62, 0.45), abs=1e-3)
    assert early.broken and not early.sideways


@pytest.mark.sim
def test_a_sinusoid_whose_frequency_is_still_estimated_is_caught_on_a_provisional_plan():
    """experiments/sinusoidal.yaml at 0.3 m/s, ω estimated: the estimate is stable only after the object has left
    the arm's reach (3.2 s median), so waiting for it grasps nothing; the plan made on the provisional estimate,
    refined while the hand waits, grasps it."""
    from dgrasp.trial.run import run_trial

    spec = load_spec(EXPERIMENTS / "sinusoidal.yaml", ["path.speed=0.3", "controller.type=intercept"])
    waiting = load_spec(
        EXPERIMENTS / "sinusoidal.yaml", ["path.speed=0.3", "controller.type=intercept", "planner.provisional=false"]
    )
    provisional, waited = run_trial(spec, 0), run_trial(waiting, 0)
    assert provisional.success, provisional.detail
    assert provisional.t_converged < provisional.t_intercept - 1.0
    assert not waited.success and waited.failure_reason == "no_feasible_intercept"
