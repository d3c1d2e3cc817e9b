"""The intercept controller driven against a fake gantry robot, without PyBullet: its phases in order, its
decisions, each failure reason it gives, and the compute it charges."""

import math
from pathlib import Path

import pytest

from dgrasp.controllers import InterceptController
from dgrasp.controllers.base import Closed, Committed, Lifted, Phase, Settled
from dgrasp.controllers.interface import FollowTrajectory
from dgrasp.failures import Failure
from dgrasp.planning.compute import ComputeModel
from dgrasp.planning.grasp import Ungraspable
from dgrasp.spec import load_spec
from tests.controllers.gantry import IK_CALL_S, Gantry, drive

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


@pytest.fixture
def spec():
    return load_spec(EXPERIMENTS / "linear.yaml", ["observer.noise_std=0", "planner.horizon=4"])


def test_it_goes_through_every_phase_and_claims_a_grasp(spec):
    controller, robot = InterceptController(spec), Gantry()
    run = drive(controller, robot)
    assert controller.outcome.failure is None
    order = [Phase.OBSERVING, Phase.THINKING, Phase.MOVING, Phase.DESCENDING, Phase.WAITING, Phase.CLOSING]
    assert [p for p in run.phases if p in (*order, Phase.LIFTING)] == [*order, Phase.LIFTING]
    kinds = [type(d) for d in run.decisions]
    assert kinds == [Committed, Closed, Settled, Lifted]
    committed, lifted = run.decisions[0], run.decisions[-1]
    assert committed.t > committed.now and lifted.t > committed.t
    x, y = committed.xy  # the object is met on its line, where it will be at the meeting time
    assert x == pytest.approx(0.6, abs=1e-6) and y == pytest.approx(0.4 - 0.1 * committed.t, abs=2e-3)


def test_every_solve_it_asks_for_is_charged_and_its_report_counts_them(spec):
    controller, robot = InterceptController(spec), Gantry()
    drive(controller, robot)
    report = controller.metrics()
    ledger = robot.ledger
    assert ledger.solves >= 2 * report.ik_candidates > 0
    assert ledger.charged_s == pytest.approx(ledger.solves * IK_CALL_S + ledger.passes * 0.001)
    assert report.plans >= 1 and 0 < report.ik_feasible <= report.ik_candidates
    assert report.t_intercept == pytest.approx(report.t_arrival_planned)
    assert report.observations > 0 and report.t_converged < report.t_intercept


def first_move_delay(run) -> float:
    """From the observation a plan was made on to the start of the arm's first move (s)."""
    start = next(c.start for c in run.commands if isinstance(c, FollowTrajectory))
    return start - run.decisions[0].now


def test_the_arm_moves_only_once_the_charged_planning_time_has_passed(spec):
    """The same pass with a 10× slower IK: the arm starts later by what the pass's extra solves were charged."""
    fast_robot, slow_robot = Gantry(), Gantry()
    slow_robot.ledger.model = ComputeModel("model", 0.001, 10 * IK_CALL_S)
    fast, slow = drive(InterceptController(spec), fast_robot), drive(InterceptController(spec), slow_robot)
    assert fast.decisions[0].now == slow.decisions[0].now  # the same observation decided
    assert first_move_delay(fast) >= 2 * IK_CALL_S  # at least one candidate's two solves
    assert first_move_delay(slow) > first_move_delay(fast) + 2 * 9 * IK_CALL_S - 1 / 240


def test_an_object_never_seen_ends_not_converged_at_the_horizon(spec):
    controller = InterceptController(spec)
    run = drive(controller, Gantry(), seen=False, max_s=spec.planner.horizon + 1)
    assert controller.outcome is not None and controller.outcome.failure == Failure.NOT_CONVERGED
    assert run.t_end == pytest.approx(spec.planner.horizon, abs=0.01)


def test_a_robot_that_reaches_nothing_ends_no_feasible_intercept(spec):
    controller = InterceptController(spec)
    drive(controller, Gantry(reachable=False), max_s=spec.planner.horizon + 1)
    assert controller.outcome.failure == Failure.NO_FEASIBLE_INTERCEPT
    assert controller.metrics().ik_feasible == 0 < controller.metrics().ik_candidates


def test_an_object_no_grasp_fits_is_refused_at_reset(spec):
    controller = InterceptController(spec)
    run = drive(controller, Gantry(grasp=Ungraspable("wider than the opening")))
    assert controller.outcome.failure == Failure.UNGRASPABLE and run.decisions == []


def test_a_lift_without_ik_ends_unreachable_lift(spec):
    controller = InterceptController(spec)
    run = drive(controller, Gantry(lift_reachable=False))
    assert controller.outcome.failure == Failure.UNREACHABLE_LIFT
    assert [type(d) for d in run.decisions] == [Committed, Closed, Settled]
    assert not math.isnan(controller.metrics().t_intercept)


def test_every_controller_has_a_view_for_renderers():
    """A renderer asks any controller for its view; one subclassing Controller directly inherits the phase's."""
    from dgrasp.controllers.base import Controller

    class Parked(Controller):
        def reset(self, robot, first):
            return None

        def act(self, step):
            return None

    view = Parked(load_spec(EXPERIMENTS / "smoke.yaml")).view()
    assert view.phase == "ramp" and view.intercept is None
