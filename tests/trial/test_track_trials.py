"""Grasping on the move: the tracking controller's pure parts against analytic answers, and real trials whose
joints stay within the datasheet's limits."""

import math

import numpy as np
import pytest

from dgrasp.controllers.grasp_frame import Carry, HeightSchedule, grasp_yaw, nearest_equivalent
from dgrasp.planning import otg
from dgrasp.planning.plans import down_quaternion
from dgrasp.planning.rates import least_peak_velocity, limited, peak_ratio
from dgrasp.predict.derivatives import object_motion
from tests.limits import A_TOL, V_TOL


def test_object_motion_of_a_circle_is_exact():
    r, w = 0.15, 2.0

    def circle(ts):
        ts = np.asarray(ts)
        return np.stack([0.6 + r * np.cos(w * ts), r * np.sin(w * ts)], axis=-1)

    m = object_motion(circle, 0.3)
    assert np.allclose(m.xy, circle([0.3])[0])
    assert np.allclose(m.velocity, [-r * w * math.sin(0.6), r * w * math.cos(0.6)], rtol=1e-3)
    assert m.heading_rate == pytest.approx(w, rel=1e-3)
    assert m.heading == pytest.approx(0.6 + math.pi / 2, abs=1e-3)


def test_height_schedule_moves_rest_to_rest_within_its_limits():
    h = HeightSchedule(grasp=0.065, approach=0.145, descend_speed=0.4, lift_speed=0.5, lift_height=0.15)
    h.t_descend = 1.0
    ts = np.arange(0.9, 1.6, 0.001)
    z = np.array([h.at(t)[0] for t in ts])
    vz = np.array([h.at(t)[1] for t in ts])
    assert z[0] == pytest.approx(0.145) and z[-1] == pytest.approx(0.065)
    assert np.all(np.abs(vz) <= 0.4 + 1e-12) and np.allclose(np.gradient(z, ts), vz, atol=0.01)
    assert np.max(np.abs(np.diff(vz) / 0.001)) <= h.accel + 1e-6
    assert h.at_grasp_height() == pytest.approx(ts[np.argmax(z <= 0.065 + 1e-9)], abs=0.002)
    h.t_lift = 2.0
    assert h.at(2.0 + 2.0)[0] == pytest.approx(0.065 + 0.15)


def test_a_held_descent_resumes_where_it_was_and_reaches_the_grasp_height_that_much_later():
    h = HeightSchedule(grasp=0.065, approach=0.145, descend_speed=0.4, lift_speed=0.5, lift_height=0.15)
    h.t_descend = 1.0
    z_before, done = h.at(1.1)[0], h.at_grasp_height()
    h.held = 0.25  # the tracking controller held the descent for 0.25 s (the hand was off the object)
    assert h.at(1.35)[0] == pytest.approx(z_before) and h.at_grasp_height() == pytest.approx(done + 0.25)


@pytest.mark.sim
def test_a_driving_fetch_holds_its_descent_while_off_the_cube_and_grasps_it():
    """Trial 8 of mobile.yaml: the base brakes while the Fetch tracks and the hand falls 11 mm behind; with the
    descent held until it is back on the cube it grasps it (without the hold its palm hit the cube)."""
    from dgrasp.spec import load_spec
    from dgrasp.trial.run import run_trial
    from tests.conftest import EXPERIMENTS

    spec = load_spec(EXPERIMENTS / "mobile.yaml", ["robot=fetch", "controller.type=track"])
    result = run_trial(spec, 8)
    assert result.success, result.detail


def test_carry_brakes_to_rest_along_the_motion():
    c = Carry(1.0, np.array([0.6, 0.0]), np.array([0.0, -0.6]), 0.0, brake=3.0)
    assert c.stop == pytest.approx(1.2)
    xy, v = c.at(1.2 + 1.0)
    assert np.allclose(xy, [0.6, -0.06]) and np.allclose(v, 0.0)  # 0.6²/(2·3) = 0.06 m
    assert np.allclose(c.at(1.1)[1], [0.0, -0.3])


def test_yaw_helpers():
    assert grasp_yaw(down_quaternion(0.7)) == pytest.approx(0.7)
    assert nearest_equivalent(0.1 + 3 * math.pi / 2, 0.0) == pytest.approx(0.1)


@pytest.mark.parametrize("seed", range(5))
def test_least_peak_velocity_is_the_best_null_space_choice(seed):
    rng = np.random.default_rng(seed)
    J, twist, v = rng.normal(size=(6, 7)), rng.normal(size=6), rng.uniform(1, 3, 7)
    qd = least_peak_velocity(J, twist, v)
    assert np.allclose(J @ qd, twist, atol=1e-3)
    n, qd0 = np.linalg.svd(J)[2][-1], np.linalg.pinv(J) @ twist
    brute = min(peak_ratio(qd0 + a * n, v) for a in np.linspace(-20, 20, 20001))
    assert peak_ratio(qd, v) <= brute + 1e-3
    assert peak_ratio(limited(qd, v, 0.5), v) <= 0.5 + 1e-12


def test_online_trajectories_reach_a_moving_target_within_all_limits():
    lim = otg.Limits(np.full(7, -3.0), np.full(7, 3.0), np.full(7, 2.0), np.full(7, 10.0), np.full(7, 1000.0))
    start = otg.JointState(np.zeros(7), np.full(7, 0.3), np.zeros(7))
    target = otg.JointState(np.linspace(-0.5, 0.5, 7), np.full(7, -0.4), np.zeros(7))
    plan = otg.plan(start, target, lim, minimum_duration=0.8)
    assert plan.ok and plan.trajectory.duration == pytest.approx(0.8)
    ts = np.linspace(0.0, plan.trajectory.duration, 2001)
    states = [plan.trajectory.state(t) for t in ts]
    q, qd, qdd = (np.array([getattr(s, k) for s in states]) for k in ("q", "qd", "qdd"))
    assert np.allclose(q[-1], target.q, atol=1e-6) and np.allclose(qd[-1], target.qd, atol=1e-6)
    assert np.all(np.abs(qd) <= 2.0 + 1e-9) and np.all(np.abs(qdd) <= 10.0 + 1e-9)
    assert np.allclose(plan.trajectory.state(1.0).q, target.q + 0.2 * target.qd)  # it keeps the target velocity
    assert not otg.plan(start, otg.JointState(target.q, np.full(7, 3.0), np.zeros(7)), lim).ok


def test_an_online_trajectory_that_would_leave_a_joints_range_is_refused():
    """Ruckig's community version does not enforce position limits: moving at 2 rad/s toward a target 0.1 rad
    short of the range's end (stopping takes 0.2 rad), the time-optimal trajectory overshoots it (a joint there
    stops dead: 1.30x in a committed trial)."""
    lim = otg.Limits(np.full(7, -1.0), np.full(7, 1.0), np.full(7, 2.0), np.full(7, 10.0), np.full(7, 1000.0))
    start, near = otg.JointState(np.full(7, 0.85), np.full(7, 2.0), np.zeros(7)), np.full(7, 0.9)
    refused = otg.plan(start, otg.JointState(near, np.zeros(7), np.zeros(7)), lim)
    assert not refused.ok and "leave its range" in refused.reason
    inside = otg.plan(otg.JointState.at_rest(np.full(7, 0.85)), otg.JointState(near, np.zeros(7), np.zeros(7)), lim)
    q = np.array([inside.trajectory.state(t).q for t in np.linspace(0, inside.trajectory.duration, 500)])
    assert inside.ok and q.max() <= 1.0 - otg.RANGE_MARGIN


@pytest.mark.sim
@pytest.mark.parametrize("speed", [0.2, 0.7])
def test_a_track_trial_grasps_on_the_move_within_the_joint_limits(speed):
    from dgrasp.spec import load_spec
    from dgrasp.trial.run import run_trial
    from tests.conftest import EXPERIMENTS

    sets = [f"path.speed={speed}", "path.start_distance=0.6"]
    track = run_trial(load_spec(EXPERIMENTS / "linear.yaml", [*sets, "controller.type=track"]), 0)
    assert track.success, (track.failure_reason, track.detail)
    assert track.peak_qd_ratio <= V_TOL and track.peak_qdd_ratio <= A_TOL, (track.peak_qd_ratio, track.peak_qdd_ratio)
    assert 0 < track.t_converged < track.t_intercept < track.grasp_time
    assert track.ik_solves > 0 and track.compute_charged_s > 0
    if speed == 0.2:  # the static grasp is slower here (and cannot be set up at all at 0.7 m/s)
        intercept = run_trial(load_spec(EXPERIMENTS / "linear.yaml", sets), 0)
        assert intercept.success and track.grasp_time < intercept.grasp_time


@pytest.mark.sim
@pytest.mark.parametrize(("direction", "side"), [(-1, 0.3), (1, -0.3)])
def test_the_fast_belt_cell_grasps_at_1_m_s_within_the_joint_limits(direction, side):
    """experiments/linear-fast.yaml at 1.0 m/s, the arm waiting 0.3 m upstream either way: grasped, the joints within
    the tolerance, the meeting upstream of the robot's axis; the same belt in linear.yaml's cell (x = 0.6 m, the arm
    over the belt's middle, the hand fully open) finds no meeting."""
    from dgrasp.failures import Failure
    from dgrasp.spec import load_spec
    from dgrasp.trial.run import run_trial
    from tests.conftest import EXPERIMENTS

    sides = [f"path.direction={direction}", f"arm.pregrasp=[0.7,{side}]"]
    for trial in (0, 1):
        fast = run_trial(load_spec(EXPERIMENTS / "linear-fast.yaml", sides), trial)
        assert fast.success, (fast.failure_reason, fast.detail)
        assert fast.peak_qd_ratio <= V_TOL and fast.peak_qdd_ratio <= A_TOL, (fast.peak_qd_ratio, fast.peak_qdd_ratio)
        assert fast.intercept_y * side > 0  # met upstream, before the object reaches the robot's axis
    sets = ["path.speed=1.0", "path.start_distance=0.6", f"path.direction={direction}", "controller.type=track"]
    plain = run_trial(load_spec(EXPERIMENTS / "linear.yaml", sets), 0)
    assert plain.failure_reason == Failure.NO_FEASIBLE_INTERCEPT.value


@pytest.mark.sim
def test_the_velocity_layer_keeps_speed_acceleration_and_range():
    """Driven far too fast, for long: every step's commanded joint velocity and acceleration stay within the limits,
    and joints brake to rest at the end of their range instead of hitting it."""
    from dgrasp.planning.compute import ComputeLedger, ComputeModel
    from dgrasp.sim.kinematics import Kinematics
    from dgrasp.sim.servo import RANGE_MARGIN, VelocityServo
    from dgrasp.spec import ExperimentSpec
    from dgrasp.trial.env import setting_resources

    spec = ExperimentSpec()
    res, table = setting_resources(spec)
    robot = Kinematics(res, table, ComputeLedger(ComputeModel("model", 0.0, 0.0)), lambda: res.q_pregrasp)
    lim, dt = robot.limits, 1 / 240
    servo = VelocityServo(res.ik, lim, robot.ledger, res.q_pregrasp, np.zeros(7), dt)
    servo.set((0.0, -3.0, 0.0), 6.0)  # 3 m/s sideways and 6 rad/s of yaw: beyond what the arm can do
    qd_prev = np.zeros(7)
    for _ in range(480):
        q, qd = servo.step()
        assert np.all(np.abs(qd) <= lim.v_max + 1e-9)
        assert np.all(np.abs(qd - qd_prev) <= lim.a_max * dt + 1e-9)
        assert np.all(q >= lim.lower - 1e-9) and np.all(q <= lim.upper + 1e-9)
        # and they brake to rest inside RANGE_MARGIN, where the measured joints (a little ahead) still have room
        assert np.all(q >= lim.lower + RANGE_MARGIN / 2) and np.all(q <= lim.upper - RANGE_MARGIN / 2)
        qd_prev = qd
    assert robot.ledger.servo_steps == 480


@pytest.mark.sim
def test_carrying_the_cube_off_a_turntable_brakes_the_wrist_before_its_range_ends():
    """Measured on the committed circle study (0.2 m/s, trial 5): during the lift the wrist counter-rotates at
    2.4 rad/s into the end of its range; the velocity layer's common scaling left it too fast to stop, the joint
    stopped dead at its limit and the acceleration peaked at 2.7x the datasheet."""
    from dgrasp.spec import load_spec
    from dgrasp.trial.run import run_trial
    from tests.conftest import EXPERIMENTS

    spec = load_spec(EXPERIMENTS / "circular.yaml", ["path.speed=0.2", "controller.type=track"])
    row = run_trial(spec, 5)
    assert row.success and row.peak_qd_ratio <= V_TOL and row.peak_qdd_ratio <= A_TOL, row.peak_qdd_ratio


def test_a_backed_off_descent_rises_smoothly_to_the_approach_and_waits_there():
    """back_off turns the descent from where the schedule is back up to the approach height (a rest-to-rest
    trapezoid within the descent's speed and acceleration) and holds there until the next t_descend (m, s)."""
    h = HeightSchedule(grasp=0.065, approach=0.145, descend_speed=0.4, lift_speed=0.5, lift_height=0.15)
    h.t_descend = 1.0
    z_then = h.at(1.15)[0]
    h.back_off(1.15)
    assert h.at(1.15)[0] == pytest.approx(z_then) and not h.backed_off(1.16)
    ts = np.arange(1.15, 2.0, 0.001)
    z = np.array([h.at(t)[0] for t in ts])
    vz = np.array([h.at(t)[1] for t in ts])
    assert np.all(np.diff(z) >= -1e-12) and z[-1] == pytest.approx(0.145) and np.all(np.abs(vz) <= 0.4 + 1e-12)
    assert np.max(np.abs(np.diff(vz) / 0.001)) <= h.accel + 1e-6 and h.backed_off(2.0)
    h.t_descend = 2.5  # aligned again: the descent starts over from the approach height
    assert h.at(2.5)[0] == pytest.approx(0.145) and h.at(2.5 + h.descent_s())[0] == pytest.approx(0.065)
