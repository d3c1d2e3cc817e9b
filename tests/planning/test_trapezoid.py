import numpy as np
import pytest

from dgrasp.planning.trapezoid import Trapezoid, gripper_close_time

V = np.array([2.0, 1.0, 3.0])
A = np.array([10.0, 5.0, 20.0])


def limits_respected(traj, v_max, a_max, n=4001):
    t = np.linspace(0, traj.duration, n)
    _, qd = traj.sample(t)
    qdd = np.gradient(qd, t, axis=0)
    return np.all(np.abs(qd) <= v_max * (1 + 1e-9)), np.all(np.abs(qdd[2:-2]) <= a_max * 1.02)


@pytest.mark.parametrize("dq", [[0.5, 0.2, -0.1], [3.0, -1.0, 0.5], [0.01, 0.0, 0.0], [0.0, 2.5, 0.0]])
def test_two_point_trapezoid_is_within_limits_and_tight(dq):
    traj = Trapezoid.plan([np.zeros(3), np.array(dq)], V, A)
    q, qd = traj.sample(np.array([0.0, traj.duration]))
    assert np.allclose(q[0], 0) and np.allclose(q[1], dq) and np.allclose(qd, 0)
    v_ok, a_ok = limits_respected(traj, V, A)
    assert v_ok and a_ok
    # tight: some joint reaches its velocity limit or (triangular profile) its acceleration limit
    _, qd = traj.sample(np.linspace(0, traj.duration, 4001))
    peak = np.abs(qd).max(axis=0) / V
    accel = np.abs(np.array(dq)) * (traj.peak_rate / traj.t_acc) / A
    assert np.isclose(peak.max(), 1.0, atol=1e-3) or np.isclose(accel.max(), 1.0, atol=1e-9)


def test_joints_are_synchronised():
    traj = Trapezoid.plan([np.zeros(3), np.array([1.0, -0.5, 0.25])], V, A)
    s, _ = traj.profile(np.linspace(0, traj.duration, 50))
    q, _ = traj.sample(np.linspace(0, traj.duration, 50))
    assert np.allclose(q, np.outer(s, [1.0, -0.5, 0.25]))


def test_single_joint_time_is_the_textbook_trapezoid():
    traj = Trapezoid.plan([[0.0], [2.0]], [1.0], [2.0])
    assert traj.duration == pytest.approx(2.0 / 1.0 + 1.0 / 2.0)
    traj = Trapezoid.plan([[0.0], [0.25]], [1.0], [2.0])
    assert traj.duration == pytest.approx(2 * np.sqrt(0.25 / 2.0))


def test_polyline_passes_through_waypoints_within_limits():
    w = np.array([[0.0, 0.0, 0.0], [0.2, 0.1, 0.0], [0.4, 0.1, 0.1], [0.6, 0.0, 0.3]])
    traj = Trapezoid.plan(w, V, A)
    for k, knot in enumerate(traj.knots):
        s = knot
        # find t with profile(t) == s by bisection
        lo, hi = 0.0, traj.duration
        for _ in range(60):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if traj.profile(mid)[0] < s else (lo, mid)
        assert np.allclose(traj.sample(hi)[0], w[k], atol=1e-6)
    assert limits_respected(traj, V, A) == (True, True)


@pytest.mark.parametrize("seed", range(5))
def test_multi_point_moves_keep_velocity_and_acceleration_limits_everywhere(seed):
    """Across the waypoints too: the path is C¹, so no velocity jump (an infinite acceleration) at a knot."""
    rng = np.random.default_rng(seed)
    w = np.cumsum(rng.normal(0.0, 0.3, (6, 3)), axis=0)
    traj = Trapezoid.plan(w, V, A)
    t = np.linspace(0, traj.duration, 20001)
    _, qd = traj.sample(t)
    qdd = np.gradient(qd, t, axis=0)
    assert np.abs(qd).max(axis=0).max() <= 1.0 * V.max() and np.all(np.abs(qd) <= V * (1 + 1e-9))
    assert np.all(np.abs(qdd[2:-2]) <= A * 1.02), np.abs(qdd).max(axis=0) / A


def test_a_straight_pair_is_unchanged_by_the_curve():
    w = [np.zeros(3), np.array([0.5, 0.2, -0.1])]
    traj = Trapezoid.plan(w, V, A)
    q, _ = traj.sample(np.linspace(0, traj.duration, 11))
    s, _ = traj.profile(np.linspace(0, traj.duration, 11))
    assert np.allclose(q, np.outer(s, w[1]), atol=1e-12)


def test_zero_motion_has_zero_duration():
    traj = Trapezoid.plan([np.ones(3), np.ones(3)], V, A)
    assert traj.duration == 0.0
    assert np.allclose(traj.sample(1.0)[0], 1.0)


def test_gripper_close_time():
    assert gripper_close_time(0.08, 0.05, 0.1) == pytest.approx(0.3)


@pytest.mark.parametrize("waypoints", [2, 3, 5])
def test_a_sampled_series_is_sample_bit_for_bit(waypoints):
    # an arm streams one sample per physics step from one vectorised call: it must equal the scalar samples exactly
    rng = np.random.default_rng(waypoints)
    traj = Trapezoid.plan(rng.uniform(-2, 2, (waypoints, 7)), rng.uniform(1, 2.6, 7), rng.uniform(5, 20, 7))
    ts = [-0.01]
    while ts[-1] < traj.duration + 0.02:
        ts.append(ts[-1] + 1 / 240)
    q, qd = traj.sample_series(ts)
    for i, t in enumerate(ts):
        qi, qdi = traj.sample(t)
        assert np.array_equal(q[i], qi) and np.array_equal(qd[i], qdi), f"step {i}, t = {t}"
    still = Trapezoid.plan([np.ones(7), np.ones(7)], np.ones(7), np.ones(7))
    q, qd = still.sample_series([0.0, 0.5])
    assert np.array_equal(q, np.ones((2, 7))) and not qd.any()
