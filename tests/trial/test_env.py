"""The environment/controller seam: a new controller is one class, named by its import path; the environment charges
compute and perceives as documented."""

import numpy as np
import pytest

from dgrasp.controllers.base import Controller, ControllerReport
from dgrasp.controllers.interface import FollowTrajectory, Perceive, Think
from dgrasp.failures import Failure
from dgrasp.planning.trapezoid import Trapezoid
from dgrasp.spec import load_spec, with_overrides
from dgrasp.trial.env import Env
from dgrasp.trial.run import run_trial
from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim


class WatchController(Controller):
    """The smallest controller: it watches the object for two seconds and never grasps."""

    def reset(self, robot, first):
        self.seen = 0

    def observe(self, step):
        self.seen += len(step.observations)

    def act(self, step):
        if step.t >= 2.0:
            self.finish(Failure.NOT_ATTEMPTED, f"watched {self.seen} observations")

    def metrics(self):
        return ControllerReport(observations=self.seen)


@pytest.fixture
def smoke():
    return load_spec(EXPERIMENTS / "smoke.yaml")


def test_a_controller_defined_outside_dgrasp_runs_by_its_import_path(smoke):
    spec = with_overrides(smoke, ["controller.type=tests.trial.test_env:WatchController"])
    result = run_trial(spec, 0)
    assert not result.success and result.failure_reason == "not_attempted"
    assert result.observations == 121 and "watched 121" in result.detail  # 60 Hz from t = 0 to 2 s, both ends
    assert result.plans == 0 and result.ik_solves == 0 and result.compute_charged_s == 0
    assert 2.0 <= result.sim_s < 2.0 + 1.5 / smoke.sim.rate_hz


def test_an_unknown_controller_is_a_spec_error(smoke):
    with pytest.raises(ValueError, match=r"controller.type: unknown controller .watch.; allowed: intercept"):
        with_overrides(smoke, ["controller.type=watch"])


def test_the_environment_perceives_at_its_rate_and_not_before_the_first_observation(smoke):
    with Env(smoke) as env:
        step = env.reset(0)
        times = []
        while step.t < 1.0:
            step = env.step()
            times += [o.t for o in step.observations]  # t = 0, 1/60, …, 1.0
        assert times[0] >= 0 and len(times) == 61 and np.allclose(np.diff(times), 1 / 60, atol=1 / 240 + 1e-9)
        env.step(Perceive(False))
        assert all(not env.step().observations for _ in range(30))


def test_compute_keeps_the_planning_thread_busy_and_delays_what_follows(smoke):
    with Env(smoke) as env:
        env.reset(0)
        step = env.step()
        t0 = step.t
        q = env.proprioception()["q"]
        motion = Trapezoid.plan([q, q + 0.1], env.res.model.v_max, env.res.model.a_max)
        step = env.step([Think(0.2), FollowTrajectory(motion)])
        assert step.busy_until == pytest.approx(t0 + 0.2) and env.ledger.charged_s == pytest.approx(0.2)
        assert env.world.arm.motion_start == pytest.approx(t0 + 0.2)  # the command waited for the compute
        while env.world.t < t0 + 0.2 - 1e-9:
            env.step()
            assert np.allclose(env.proprioception()["q"], q, atol=2e-3)  # the arm held still meanwhile
