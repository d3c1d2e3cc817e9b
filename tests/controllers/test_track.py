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
from dgrasp.planning.grasp import Ungraspable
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
