"""The tracking controller driven against a fake gantry robot, without PyBullet: it meets the object, tracks it,
closes while moving with it and lifts; its failure reasons; the compute of every tick is charged."""

import math
from pathlib import Path

import numpy as np
import pytest

from dgrasp.controllers import TrackController
from dgrasp.controllers.base import Closed, Committed, Lifted, Phase, Settled
from dgrasp.controllers.grasp_frame import grasp_yaw
from dgrasp.controllers.interface import FollowTrajectory, GraspVelocity
from dgrasp.failures import Failure
from dgrasp.planning.grasp import Grasp, Ungraspable
from dgrasp.spec import load_spec
from tests.controllers.gantry import Gantry, drive

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


@pytest.fixture
def spec():
    return load_spec(
        EXPERIMENTS / "linear.yaml", ["observer.noise_std=0", "controller.type=track", "planner.horizon=4"]
    )


def test_the_gantrys_forward_kinematics_points_the_frame_at_its_yaw():
    for yaw in (-2.0, 0.0, 0.7, 3.0):
        assert grasp_yaw(Gantry().forward(np.array([0.5, 0.1, 0.2, yaw]))[1]) == pytest.approx(yaw)


def test_it_meets_tracks_closes_on_the_move_and_lifts(spec):
    controller, robot = TrackController(spec), Gantry()
    run = drive(controller, robot, speed=0.3)
    assert controller.outcome.failure is None, controller.outcome
    order = [Phase.OBSERVING, Phase.THINKING, Phase.MOVING, Phase.TRACKING, Phase.CLOSING, Phase.LIFTING]
    assert [p for p in run.phases if p in order] == order
    assert [type(d) for d in run.decisions] == [Committed, Closed, Settled, Lifted]
    committed, closed, t_closed = run.decisions[0], run.decisions[1], run.decided_at[1]
    assert committed.xy[0] == pytest.approx(0.6, abs=1e-3)
    assert t_closed > committed.t  # closed after the meeting, while moving with the object: where it then was
    assert closed.point == pytest.approx((0.6, 0.4 - 0.3 * t_closed), abs=2e-3)
    kinds = {type(c) for c in run.commands}
    assert {FollowTrajectory, GraspVelocity} <= kinds  # online trajectories to the meeting, then velocities


def test_its_ticks_are_charged_and_its_report_says_where_it_met(spec):
    controller, robot = TrackController(spec), Gantry()
    drive(controller, robot, speed=0.3)
    ledger, report = robot.ledger, controller.metrics()
    assert ledger.solves > 0 and ledger.jacobians > 0 and ledger.otgs > 0 and ledger.charged_s > 0
    assert report.plans >= 1 and report.ik_feasible >= 1
    assert report.t_intercept == report.t_arrival_planned and not math.isnan(report.intercept_x)


def test_an_object_never_seen_ends_not_converged(spec):
    controller = TrackController(spec)
    drive(controller, Gantry(), seen=False, max_s=spec.planner.horizon + 1)
    assert controller.outcome.failure == Failure.NOT_CONVERGED


def test_an_arm_that_reaches_nothing_ends_no_feasible_intercept(spec):
    controller = TrackController(spec)
    drive(controller, Gantry(reachable=False), max_s=spec.planner.horizon + 1)
    assert controller.outcome.failure == Failure.NO_FEASIBLE_INTERCEPT


def test_an_object_no_grasp_fits_is_refused_at_reset(spec):
    controller = TrackController(spec)
    run = drive(controller, Gantry(grasp=Ungraspable("wider than the opening")))
    assert controller.outcome.failure == Failure.UNGRASPABLE and run.decisions == []


def test_a_trajectory_library_error_after_the_commitment_ends_planner_error(spec, monkeypatch):
    """The online trajectory generator fails on the state (OTGResult.error) when the arm is sent to the meeting
    point: the controller ends the trial as planner_error with the library's words, not lost_track."""
    from dgrasp.controllers import approach
    from dgrasp.planning import otg

    real = otg.plan

    def plan(start, target, limits, minimum_duration=0.0):
        if minimum_duration > 0:  # a re-plan toward the meeting point (the meeting time's trial plans have none)
            return otg.OTGResult(None, 0.0, "ruckig: [ruckig] error in step 1, dof: 6 input:", error=True)
        return real(start, target, limits, minimum_duration)

    monkeypatch.setattr(approach.otg, "plan", plan)
    controller = TrackController(spec)
    run = drive(controller, Gantry(), speed=0.3)
    assert controller.outcome.failure == Failure.PLANNER_ERROR
    assert controller.outcome.detail.startswith("ruckig: [ruckig] error in step 1, dof: 6")
    assert [type(d) for d in run.decisions] == [Committed]


def test_a_late_sighting_costs_slack_before_it_costs_the_grasp(spec):
    """When no meeting leaves meet_slack to spare (here: none can, within a short meeting horizon), the controller
    takes the one with the most time to spare instead of giving up, and still grasps."""
    base = ["observer.noise_std=0", "controller.type=track", "planner.horizon=4", "controller.track.meet_slack=2"]
    tight = load_spec(EXPERIMENTS / "linear.yaml", [*base, "controller.track.meet_horizon=0.6"])
    controller, robot = TrackController(tight), Gantry()
    run = drive(controller, robot, speed=0.3)
    assert controller.outcome.failure is None, controller.outcome
    committed, t_decided = run.decisions[0], run.decided_at[0]
    assert committed.t - t_decided < 3 * 0.6 / (1 + 2.0)  # within what the full slack would have allowed
    strict = TrackController(load_spec(EXPERIMENTS / "linear.yaml", [*base, "controller.track.meet_horizon=0.12"]))
    drive(strict, Gantry(), speed=0.3, max_s=spec.planner.horizon + 1)
    assert strict.outcome.failure == Failure.NO_FEASIBLE_INTERCEPT  # no meeting the arm can make within 0.12 s


def test_the_meeting_height_keeps_the_fingertips_above_a_tall_objects_top(spec):
    """approach_height is kept where the fingertips then clear the object's top (the cube), and raised where they
    would meet a tall object below its top (m)."""
    controller = TrackController(spec)
    robot = Gantry(z_grasp=spec.scene.belt_height + 0.025)  # the cube's centre
    controller.grasp = robot.grasp
    assert controller._approach_height(robot) == spec.controller.track.approach_height
    tall = Grasp(angle=0.0, width=0.04, z=0.14, height=0.3, half=(0.02, 0.02))
    robot = Gantry(grasp=tall, z_grasp=spec.scene.belt_height + 0.14)
    controller.grasp = tall
    top = spec.scene.belt_height + 0.3
    assert robot.z_grasp + controller._approach_height(robot) - robot.fingertip_depth == pytest.approx(top)
