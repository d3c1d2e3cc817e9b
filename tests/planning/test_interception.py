"""The interception planner, without a simulator: fake reach solvers and an exact linear prediction."""

import numpy as np
import pytest

from dgrasp.planning.compute import Budget, ComputeLedger, ComputeModel
from dgrasp.planning.interception import InterceptPlanner, Reach, arrival_time, path_headings

SOLVES = 3  # IK solves per candidate of the fake reach solvers


def line(ts):
    ts = np.asarray(ts, dtype=float)
    return np.stack([np.full_like(ts, 0.6), 0.4 - 0.1 * ts], axis=-1)


def planner(reach, tpose=lambda y: np.full(np.shape(y), 1.0), k=4, spacing=0.02, mode="model", margin=0.05):
    ledger = ComputeLedger(ComputeModel(mode, plan_call_s=0.005, ik_call_s=0.002, solves_per_candidate=SOLVES))
    reach.ledger = ledger
    return InterceptPlanner(
        t_pose=tpose,
        t_gripper=0.3,
        horizon=10.0,
        dt=0.01,
        k=k,
        spacing=spacing,
        margin=margin,
        reach=reach,
        compute=ledger,
    )


def charged(reach, ok, duration, reason="", payload=None):
    """A Reach whose SOLVES solves (1 ms wall each) are charged to the planner's ledger, as the sim's solver does."""
    before = reach.ledger.charged_s
    for _ in range(SOLVES):
        reach.ledger.charge_solve(0.001)
    return Reach(ok, duration, reason, 0.001 * SOLVES, payload, reach.ledger.charged_s - before, SOLVES)


def always(duration=1.0):
    calls = []

    def reach(xy, yaw):
        calls.append((tuple(xy), yaw))
        return charged(reach, True, duration, payload=tuple(xy))

    reach.calls = calls
    return reach


def test_earliest_point_with_time_left_is_chosen():
    reach = always(1.0)
    plan = planner(reach).plan(now=0.5, predict=line)
    # time left = t - (now + compute + t_pose + t_gripper) > margin
    compute = 0.005 + 0.002 * SOLVES * 4  # one pass, 4 candidates of SOLVES solves each, one after another
    earliest = 0.5 + compute + 1.0 + 0.3 + 0.05
    assert plan.ok
    assert plan.chosen.t == pytest.approx(np.ceil(earliest / 0.01 - 1e-9) * 0.01, abs=0.011)
    assert plan.chosen.t > earliest
    assert plan.compute_s == pytest.approx(compute)
    assert plan.solves == 4 * SOLVES and len(reach.calls) == 4 and len(plan.candidates) == 4
    assert plan.payload == plan.chosen.xy


def test_candidates_are_spaced_along_the_prediction():
    plan = planner(always(), k=5, spacing=0.03).plan(0.0, line)
    ys = [c.xy[1] for c in plan.candidates]
    assert len(ys) == 5
    assert np.all(np.diff(ys) <= -0.03 + 1e-9)
    assert all(c.yaw == pytest.approx(-np.pi / 2) for c in plan.candidates)


def test_unreachable_candidates_are_skipped():
    def reach(xy, yaw):
        ok = xy[1] < 0.2
        return charged(reach, ok, 1.0 if ok else float("nan"), "" if ok else "unreachable")

    plan = planner(reach, k=16, spacing=0.01).plan(0.0, line)
    assert plan.ok and plan.chosen.xy[1] < 0.2
    assert any(not c.feasible and c.reason == "unreachable" for c in plan.candidates)


def test_a_slower_planned_move_than_the_table_is_caught_and_learnt():
    slow = always(1.5)  # the planned move takes 0.5 s longer than the table says
    p = planner(slow, k=2, spacing=0.005)
    first = p.plan(0.0, line)
    assert not first.ok and all(c.reason == "arrives too late" for c in first.candidates)
    assert p.bias > 0.4
    second = p.plan(0.0, line)
    assert second.ok and second.chosen.time_left > 0.05


def test_no_feasible_point_within_reach():
    plan = planner(always(), tpose=lambda y: np.full(np.shape(y), np.nan)).plan(0.0, line)
    assert not plan.ok and plan.reason == "prediction never within reach"


def test_horizon_reached():
    plan = planner(always()).plan(20.0, line)
    assert not plan.ok and plan.reason == "horizon reached"


def test_measured_compute_charges_every_solve_serially_and_model_a_fixed_cost_each():
    measured = ComputeLedger(ComputeModel("measured", plan_call_s=1.0, ik_call_s=1.0))
    for wall in (0.001, 0.003, 0.002):
        measured.charge_solve(wall)
    measured.charge_pass(0.01)
    assert measured.charged_s == pytest.approx(0.01 + 0.001 + 0.003 + 0.002) and measured.solves == 3
    model = ComputeLedger(ComputeModel("model", plan_call_s=0.005, ik_call_s=0.002))
    for wall in (9.0, 9.0, 9.0):
        model.charge_solve(wall)
    model.charge_pass(123.0)
    assert model.charged_s == pytest.approx(0.005 + 3 * 0.002)
    assert model.wall_s == pytest.approx(27.0 + 123.0)


def test_an_ik_budget_admits_whole_modelled_solves_and_charges_a_timeout_up_to_its_limit():
    ledger = ComputeLedger(ComputeModel("model", plan_call_s=0.0, ik_call_s=0.002))
    budget = Budget(ledger, 0.005)
    done = 0
    while budget.allows_another():
        ledger.charge_solve(0.0)
        done += 1
    assert done == 2  # a third solve would take the candidate to 6 ms > 5 ms
    budget.time_out()
    budget.time_out()  # charged once
    assert ledger.charged_s == pytest.approx(0.005) and ledger.timeouts == 1


def test_a_plan_whose_candidates_all_time_out_says_ik_timeout():
    def reach(xy, yaw):
        return Reach(False, float("nan"), "ik_timeout: the candidate's IK time budget ran out", 0.0, None, 0.05, 1)

    plan = planner(reach).plan(0.0, line)
    assert not plan.ok and plan.reason.startswith("ik_timeout")


def test_arrival_time_on_a_line_is_exact():
    assert arrival_time(line, (0.6, 0.25), t_guess=1.2, window=0.5, dt=0.01) == pytest.approx(1.5, abs=1e-6)
    assert arrival_time(line, (0.6, 0.2537), t_guess=1.2, window=0.5, dt=0.01) == pytest.approx(1.463, abs=1e-6)


def test_headings_follow_the_path():
    t = np.linspace(0, 2 * np.pi, 400)
    circle = np.stack([np.cos(t), np.sin(t)], axis=-1)
    h = path_headings(circle)
    expected = t + np.pi / 2
    assert np.allclose(np.angle(np.exp(1j * (h - expected)))[1:-1], 0, atol=1e-3)


def test_a_straight_approach_passes_between_the_fingers_and_a_crossing_one_is_blocked():
    p = planner(always())
    p.object_half, p.opening = (0.025, 0.025), 0.08
    T = np.arange(0.0, 3.0, 0.01)
    straight = line(T)
    h = path_headings(straight)
    assert not p._blocked(200, T, straight, h, arrive=1.5)
    # a path that swings across the corridor just before the point runs into a finger
    swing = straight + np.stack([0.3 * np.clip(2.0 - T, 0, None) ** 2, np.zeros_like(T)], axis=-1)
    assert p._blocked(200, T, swing, path_headings(swing), arrive=1.5)


def test_a_cube_takes_the_quarter_turn_nearest_the_pregrasp_unless_the_object_would_run_into_it():
    """With yaw_period π/2 a cube's candidate takes the grasp yaw nearest the pre-grasp's −π/2 (the least wrist
    turn); an object that arrives across that yaw (here along −x) gets the other quarter turn instead."""
    calls = []

    def reach(xy, yaw):
        calls.append(yaw)
        return charged(reach, True, 1.0)

    p = planner(reach, k=1)
    p.object_half, p.opening, p.yaw_period, p.reference_yaw = (0.025, 0.025), 0.08, np.pi / 2, -np.pi / 2
    p.headings = lambda T: np.full(np.shape(T), 0.1)  # the cube's faces, 0.1 rad off the table axes
    plan = p.plan(0.0, line)  # the object comes along −y: the yaw nearest −π/2 lets it between the fingers
    assert plan.chosen is not None and calls[-1] == pytest.approx(0.1 - np.pi / 2)
    across = lambda ts: np.stack([0.9 - 0.1 * np.asarray(ts, dtype=float), np.zeros(np.shape(ts))], axis=-1)  # noqa: E731
    plan = p.plan(0.0, across)
    assert plan.chosen is not None and calls[-1] == pytest.approx(0.1)
    assert plan.chosen.heading == pytest.approx(0.1)  # early or late is still measured along the object's heading
