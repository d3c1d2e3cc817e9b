"""One dynamic trial end to end: a moving cube grasped by physics alone; determinism; failures as results."""

import math

import pytest

from dgrasp.spec import load_spec, with_overrides
from dgrasp.trial.run import WALL_CLOCK_COLUMNS, run_trial
from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def smoke():
    return load_spec(EXPERIMENTS / "smoke.yaml")


def comparable(row):
    return {
        k: v for k, v in row.items() if k not in WALL_CLOCK_COLUMNS and not (isinstance(v, float) and math.isnan(v))
    }


def test_a_moving_cube_is_grasped_and_lifted(smoke):
    result = run_trial(smoke, 0)
    assert result.success, result.detail
    assert result.failure_reason == ""
    assert 0 < result.t_converged < result.t_intercept < result.grasp_time < smoke.planner.horizon
    assert result.pred_error < 0.01
    assert abs(result.close_offset) < 0.02 and result.lateral_error < 0.005
    assert result.observations > smoke.predictor.min_observations
    assert result.ik_feasible >= 1 and result.compute_charged_s > 0


def test_same_seed_same_trial_and_trials_differ(smoke):
    a, b = run_trial(smoke, 1), run_trial(smoke, 1)
    assert comparable(a.row()) == comparable(b.row())
    c = run_trial(smoke, 2)
    assert c.start_offset != a.start_offset


def test_no_feasible_intercept_is_a_result_not_an_exception(smoke):
    spec = with_overrides(smoke, ["planner.horizon=0.5"])
    result = run_trial(spec, 0)
    assert not result.success and result.failure_reason in ("no_feasible_intercept", "not_converged")
    assert math.isnan(result.grasp_time)


def test_measured_compute_time_runs_and_charges_wall_time(smoke):
    spec = with_overrides(smoke, ["planner.compute_time=measured"])
    result = run_trial(spec, 0)
    assert result.success, result.detail
    assert 0 < result.compute_charged_s < 0.5


@pytest.mark.parametrize("kind", ["circular", "sinusoidal"])
def test_circle_and_sinusoid_grasps(kind):
    spec = with_overrides(load_spec(EXPERIMENTS / f"{kind}.yaml"), ["path.speed=0.2"])
    result = run_trial(spec, 0)
    assert result.success, (result.failure_reason, result.detail)
    assert 0 < result.t_converged < result.t_intercept and result.pred_error < 0.01


def test_every_solve_the_ik_layer_makes_is_charged_and_the_model_is_near_the_wall_time(smoke, monkeypatch):
    """The ledger charges exactly the solves the IK solver counts (candidates, refinement and lift), and the
    model's charge is within a factor of 5 of the time those solves and passes really took here. The clock is the
    thread's CPU time: on a shared machine the wall time of the same solves grows with the load (the charge was 0.18
    of it at load average 8), their CPU time does not."""
    import time

    from dgrasp.trial.env import setting_resources

    ik = setting_resources(smoke)[0].ik
    before = ik.calls
    monkeypatch.setattr(time, "perf_counter", time.thread_time)
    result = run_trial(smoke, 0)
    assert result.success, result.detail
    assert result.ik_solves == ik.calls - before > result.ik_candidates
    charged, p = result.compute_charged_s, smoke.planner
    assert charged == pytest.approx(result.plans * p.plan_call_s + result.ik_solves * p.ik_call_s)
    assert 1 / 5 < charged / result.compute_wall_s < 5, (charged, result.compute_wall_s)


def test_measured_mode_charges_the_wall_time_itself(smoke):
    spec = with_overrides(smoke, ["planner.compute_time=measured"])
    result = run_trial(spec, 0)
    assert result.compute_charged_s == pytest.approx(result.compute_wall_s, rel=1e-9)


def test_a_slow_solver_runs_out_of_its_ik_budget(smoke):
    spec = with_overrides(smoke, ["planner.ik_call_s=0.02", "planner.ik_timeout=0.03"])  # 6 solves > 1.5 allowed
    result = run_trial(spec, 0)
    assert not result.success and result.failure_reason == "ik_timeout", result.detail


def test_a_predictor_that_never_converges_says_so(smoke):
    spec = with_overrides(smoke, ["predictor.lam=0.8", "observer.noise_std=0.002"])  # floor 10 mm > 3 mm
    result = run_trial(spec, 0)
    assert not result.success and result.failure_reason == "not_converged"
    assert math.isnan(result.t_converged) and result.plans == 0
