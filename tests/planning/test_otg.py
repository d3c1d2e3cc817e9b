"""The online trajectory wrapper (dgrasp.planning.otg) never raises: a start state at or a rounding beyond its limits
is conditioned strictly inside them, and an error of the library is a result with `error` set (pure, no PyBullet)."""

import numpy as np
import pytest
import ruckig

from dgrasp.planning import otg

PANDA = otg.Limits(  # the Panda's limits as the trial that raised had them (dgrasp.sim robots, rad and s)
    np.array([-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671]),
    np.array([2.9671, 1.8326, 2.9671, 0, 2.9671, 3.8223, 2.9671]),
    np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]),
    np.array([15, 7.5, 10, 12.5, 15, 20, 20.0]),
    np.array([7500, 3750, 5000, 6250, 7500, 10000, 10000.0]),
)
# The state of trial 123 (seed 0) of circular.yaml at 0.3 m/s, camera at 30 Hz, controller.type track: every start
# acceleration but two exactly at its limit. Ruckig 0.19 raised RuckigError ("error in step 1, dof: 6") on it.
START = otg.JointState(
    np.array([0.5316566362738244, 0.1490062018339958, -0.2369691227174478, -2.497868703311006, 0.0509607381453336,
              2.621400708403923, -0.2009642208938249]),
    np.array([0.1925186484069212, -0.1148868052805817, 0.4316292013509889, -0.02463395491928896, 0.2973036748417042,
              0.4320705173735592, 0.000612281283467464]),
    np.array([-15, -7.5, 10, -12.5, 0, 0, -20.0]),
)  # fmt: skip
TARGET = otg.JointState(
    np.array([0.5118454394516474, 0.1252028314653278, -0.1869035992433782, -2.526559094561821, 0.04909548558406878,
              2.649101530191415, -0.2442345133339884]),
    np.array([-0.7797950525937252, -0.6010437095039792, 1.079838323468059, -0.8348954474218109, -0.4897228363414632,
              0.2790578708618295, -1.295805988161671]),
    np.zeros(7),
)  # fmt: skip
MINIMUM_S = 0.0657667


def _raw(start: otg.JointState) -> None:
    """Ruckig itself on `start` → TARGET, unconditioned (raises what it raises)."""
    inp = ruckig.InputParameter(7)
    inp.current_position, inp.current_velocity = start.q.tolist(), start.qd.tolist()
    inp.current_acceleration = start.qdd.tolist()
    inp.target_position, inp.target_velocity, inp.target_acceleration = TARGET.q.tolist(), TARGET.qd.tolist(), [0] * 7
    inp.max_velocity, inp.max_acceleration = PANDA.v_max.tolist(), PANDA.a_max.tolist()
    inp.max_jerk, inp.minimum_duration = PANDA.j_max.tolist(), MINIMUM_S
    inp.max_position, inp.min_position = PANDA.upper.tolist(), PANDA.lower.tolist()
    ruckig.Ruckig(7).calculate(inp, ruckig.Trajectory(7))


def test_the_library_raises_on_the_boundary_state_itself():
    """The case is real: unconditioned, ruckig raises on it (and RuckigError is not a RuntimeError)."""
    with pytest.raises(ruckig.RuckigError, match="error in step 1"):
        _raw(START)
    assert not issubclass(ruckig.RuckigError, RuntimeError)


@pytest.mark.parametrize("beyond", [0.0, 1e-15, 1e-12, 1e-9])
def test_a_start_at_or_a_rounding_beyond_its_limits_gets_a_trajectory_within_them(beyond):
    start = otg.JointState(START.q, START.qd, START.qdd * (1 + beyond))
    result = otg.plan(start, TARGET, PANDA, MINIMUM_S)
    assert result.ok and not result.error, result.reason
    ts = np.linspace(0.0, result.trajectory.duration, 1001)
    states = [result.trajectory.state(t) for t in ts]
    qd, qdd = np.array([s.qd for s in states]), np.array([s.qdd for s in states])
    assert np.all(np.abs(qd) <= PANDA.v_max * (1 + 1e-12)) and np.all(np.abs(qdd) <= PANDA.a_max * (1 + 1e-12))
    assert np.allclose(states[0].qdd, START.qdd, rtol=2 * otg.STATE_MARGIN, atol=0)  # it starts where it was
    assert np.allclose(states[-1].q, TARGET.q, atol=1e-6) and np.allclose(states[-1].qd, TARGET.qd, atol=1e-6)
    assert result.trajectory.duration >= MINIMUM_S


def test_a_start_velocity_at_its_limit_is_planned_too():
    start = otg.JointState(START.q, np.sign(START.qd + 1e-9) * PANDA.v_max, np.zeros(7))
    result = otg.plan(start, otg.JointState(TARGET.q + 0.3, np.zeros(7), np.zeros(7)), PANDA)
    assert result.ok and not result.error, result.reason


def test_a_library_error_is_a_result_with_error_set_not_an_exception(monkeypatch):
    class Failing:
        def __init__(self, n):
            pass

        def calculate(self, inp, trajectory):
            raise ruckig.RuckigError("\n[ruckig] error in step 2, dof: 3 input:\ninp.current_position = [...]")

    monkeypatch.setattr(otg.ruckig, "Ruckig", Failing)
    result = otg.plan(START, TARGET, PANDA, MINIMUM_S)
    assert not result.ok and result.error
    assert result.reason == "ruckig: [ruckig] error in step 2, dof: 3 input:"  # one line, not the input's dump


def test_a_non_finite_state_is_a_library_error_result_and_an_infeasible_target_is_not():
    nan = otg.JointState(START.q, START.qd, np.where(np.arange(7) == 2, np.nan, START.qdd))
    assert otg.plan(nan, TARGET, PANDA).error
    too_fast = otg.plan(START, otg.JointState(TARGET.q, PANDA.v_max * 1.5, np.zeros(7)), PANDA)
    assert not too_fast.ok and not too_fast.error
