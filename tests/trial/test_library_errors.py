"""A library's exception inside a controller (ruckig's RuckigError, numpy's LinAlgError) ends the trial as a
recorded planner_error that keeps what the trial measured; dgrasp's own exceptions still reach the batch."""

import math

import numpy as np
import pytest
import ruckig

from dgrasp.controllers import InterceptController
from dgrasp.failures import Failure
from dgrasp.spec import load_spec, with_overrides
from dgrasp.trial.run import run_trial
from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim
RAISE_AT = 1.5  # s of trial time: after the first observations and the first plan


class RaisingController(InterceptController):
    """The paper's controller, whose planning library raises at RAISE_AT (class attribute `error`)."""

    error = ruckig.RuckigError("\n[ruckig] error in step 1, dof: 6 input:\ninp.current_position = [0.5, 0.1]")

    def act(self, step):
        if step.t >= RAISE_AT:
            raise self.error
        return super().act(step)


class LinAlgController(RaisingController):
    error = np.linalg.LinAlgError("Singular matrix")


class BugController(RaisingController):
    error = KeyError("a bug in dgrasp")


class AxisBugController(RaisingController):
    error = np.exceptions.AxisError("axis 2 is out of bounds for array of dimension 1")  # a bug, raised by numpy


@pytest.fixture(scope="module")
def smoke():
    return load_spec(EXPERIMENTS / "smoke.yaml")


@pytest.mark.parametrize("cls", [RaisingController, LinAlgController])
def test_a_library_error_in_the_controller_keeps_the_trials_measured_columns(smoke, cls):
    spec = with_overrides(smoke, [f"controller.type=tests.trial.test_library_errors:{cls.__name__}"])
    result = run_trial(spec, 0)
    assert not result.success and result.failure_reason == Failure.PLANNER_ERROR.value
    where = f"{type(cls.error).__module__}.{type(cls.error).__qualname__}"
    assert result.detail.startswith(f"{where} at t = 1.5")
    assert "\n" not in result.detail and "inp.current_position" not in result.detail
    assert RAISE_AT <= result.sim_s < RAISE_AT + 1.5 / spec.sim.rate_hz
    assert result.wall_s > 0 and result.observations >= 60 and result.plans >= 1
    assert result.compute_charged_s > 0 and result.ik_solves > 0 and not math.isnan(result.t_converged)


@pytest.mark.parametrize(("cls", "kind"), [("BugController", KeyError), ("AxisBugController", IndexError)])
def test_a_bug_still_reaches_the_batch_even_when_a_library_raises_it(smoke, cls, kind):
    spec = with_overrides(smoke, [f"controller.type=tests.trial.test_library_errors:{cls}"])
    with pytest.raises(kind):  # AxisError is an IndexError: a bug in how dgrasp indexes, never a grasp's failure
        run_trial(spec, 0)
