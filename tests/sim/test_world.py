"""The physical world: belts and carriers move the object by contact, the arm by its controllers."""

import numpy as np
import pytest

from dgrasp.spec import ExperimentSpec, with_overrides

pytestmark = pytest.mark.sim

from dgrasp.planning.plans import grasp_height  # noqa: E402
from dgrasp.sim import moves  # noqa: E402
from dgrasp.sim.ik import IKSolver  # noqa: E402
from dgrasp.sim.robots import PANDA  # noqa: E402
from dgrasp.sim.world import World, WorldError  # noqa: E402
from dgrasp.trial.trace import trace  # noqa: E402


@pytest.fixture(scope="module")
def ik():
    solver = IKSolver(PANDA)
    yield solver
    solver.close()


@pytest.mark.parametrize("speed", [0.05, 0.1, 0.3, 0.5])
@pytest.mark.parametrize("direction", [-1, 1])
def test_belt_carries_the_cube_at_the_commanded_speed(speed, direction):
    start = 0.7 if direction == -1 else -0.7
    spec = with_overrides(
        ExperimentSpec(), [f"path.speed={speed}", f"path.direction={direction}", f"path.start_y={start}"]
    )
    frame = trace(spec, 3.0)
    assert frame["t"].iloc[-1] == pytest.approx(3.0, abs=0.01)
    v = np.polyfit(frame["t"], frame["y"], 1)[0]
    assert abs(v - direction * speed) / speed < 0.005, f"measured {v:+.5f} m/s"
    assert frame["z"].max() - frame["z"].min() < 0.0005
    assert (frame["x"] - 0.6).abs().max() < 0.001


def test_turntable_keeps_the_cube_on_its_circle():
    spec = with_overrides(ExperimentSpec(), ["path.type=circular", "path.radius=0.15", "path.speed=0.1"])
    frame = trace(spec, 6.0)
    r = np.hypot(frame["x"] - 0.6, frame["y"])
    assert np.sqrt(np.mean((r - 0.15) ** 2)) < 0.002
    assert frame["t"].iloc[-1] * 0.1 / 0.15 > 3.5  # more than half a turn
    # the cube turns with the table: its yaw follows the heading (mod a quarter turn)
    heading = np.arctan2(frame["y"], frame["x"] - 0.6) + np.pi / 2
    rel = np.angle(np.exp(4j * (frame["yaw"] - heading))) / 4
    assert np.abs(rel - rel[0]).max() < np.radians(2)


def test_carrier_plate_follows_the_sinusoid():
    spec = with_overrides(ExperimentSpec(), ["path.type=sinusoidal", "path.amplitude=0.08", "path.frequency=0.25"])
    frame = trace(spec, 6.0)
    dev = np.hypot(frame["x"] - frame["x_ref"], frame["y"] - frame["y_ref"])
    assert np.sqrt(np.mean(dev**2)) < 0.002
    assert frame["x"].max() - frame["x"].min() > 0.15  # it really sways by ±0.08 m


def test_same_spec_and_seed_give_an_identical_trace():
    spec = with_overrides(ExperimentSpec(), ["path.type=circular"])
    a, b = trace(spec, 1.0), trace(spec, 1.0)
    assert a.to_csv() == b.to_csv()


def test_world_reports_an_object_off_the_table():
    spec = ExperimentSpec()
    with World(spec) as world:
        world.client.resetBasePositionAndOrientation(world.object, [0.6, 3.0, 0.1], [0, 0, 0, 1])
        with pytest.raises(WorldError, match="out_of_workspace"):
            world.step()


def test_ik_is_verified_by_forward_kinematics(ik):
    seed = np.asarray(PANDA.ready)
    ok = ik.solve((0.6, 0.2, 0.1), -np.pi / 2, seed)
    assert ok.success and ok.position_error < 1e-4
    pos, _ = ik.forward(ok.q)
    assert np.linalg.norm(pos - [0.6, 0.2, 0.1]) < 1e-4
    far = ik.solve((1.6, 0.0, 0.1), -np.pi / 2, seed)
    assert not far.success and far.position_error > 0.1


EDGE_SEED = (0.3656952322, -0.3649011589, -0.3714575362, -2.6447350168, -0.1738387039, 2.2952208741, -0.6528435133)
TARGETS = {  # (position, yaw, seed): met by the tracking controller's meet search and a sinusoid trial's servo
    "33 mm out of reach": ((0.612, -0.729, 0.105), -1.56, PANDA.ready),
    "at the edge of reach": ((0.8545421917074193, 0.4725107406670648, 0.105), 2.340765958401767, EDGE_SEED),
    "within reach": ((0.6, 0.2, 0.1), -np.pi / 2, PANDA.ready),
}


@pytest.mark.parametrize("name", list(TARGETS))
def test_ik_gives_up_only_where_more_calls_would_not_reach(ik, monkeypatch, name):
    """The stall exit (three calls in a row gaining under 1 % on a miss over 1 mm) changes no answer that more calls
    would find: against the same solve without it, the same success, joints and yaw. A target 33 mm out of reach
    is given up after a few calls, not 20 per yaw, missing by what 20 would miss; one at the edge of reach, whose miss
    creeps down by under 1 % a call near tol, is not given up."""
    import dgrasp.sim.ik as ik_module

    position, yaw, seed = TARGETS[name]
    quick = ik.solve(position, yaw, np.asarray(seed, dtype=float))
    monkeypatch.setattr(ik_module, "STALL_CALLS", 10**6)
    patient = ik.solve(position, yaw, np.asarray(seed, dtype=float))
    assert quick.success == patient.success and quick.yaw == patient.yaw
    if patient.success:
        np.testing.assert_array_equal(quick.q, patient.q)
        assert quick.iterations == patient.iterations
    else:
        assert quick.iterations < patient.iterations // 2
        assert quick.position_error == pytest.approx(patient.position_error, rel=0.01)
    if name != "at the edge of reach":  # that one is reached 0.09998 mm off (tol 0.1 mm): either way on another build
        assert quick.success == (name == "within reach")


@pytest.mark.parametrize(("pregrasp", "turned"), [((0.6, 0.0), False), ((0.7, 0.3), False), ((0.7, -0.3), True)])
def test_the_pregrasp_wrist_is_nearest_the_middle_of_its_range(ik, pregrasp, turned):
    """The pre-grasp pose: the IK answer nearest the ready pose, its wrist turned by π if that centres it (the grasp
    frame stays put, its yaw a half turn on). On the robot's axis and 0.3 m to its left the answer is kept; 0.3 m to
    its right the answer's joint 7 is 1.78 rad, 1.19 rad from its limit, which a belt run past it reaches."""
    from dgrasp.planning.plans import PREGRASP_YAW, down_quaternion
    from dgrasp.sim.ik import quaternion_angle
    from dgrasp.sim.kinematics import pregrasp_joints

    spec = with_overrides(ExperimentSpec(), (f"arm.pregrasp=[{pregrasp[0]},{pregrasp[1]}]", "arm.hover=0.15"))
    nearest_ready = ik.solve((*pregrasp, 0.15), PREGRASP_YAW, np.asarray(PANDA.ready)).q
    q = pregrasp_joints(ik, spec, PANDA)
    np.testing.assert_array_equal(q[:-1], nearest_ready[:-1])
    assert (q[-1] != nearest_ready[-1]) == turned
    assert abs(q[-1]) <= abs(nearest_ready[-1])  # the Panda's joint 7 range is symmetric about 0
    position, quaternion = ik.forward(q)
    np.testing.assert_allclose(position, (*pregrasp, 0.15), atol=1e-4)
    yaws = (PREGRASP_YAW, PREGRASP_YAW + np.pi)
    assert min(quaternion_angle(quaternion, down_quaternion(y)) for y in yaws) < 1e-3


@pytest.fixture(scope="module")
def sweep_points():
    from dgrasp.sim.move_timer import SweepContext

    ctx = SweepContext(ExperimentSpec())
    return [ctx.measure(i, y) for i, y in enumerate(np.linspace(0.4, -0.4, 5))]


def test_planned_arm_moves_take_the_planned_time(sweep_points):
    for row in sweep_points:
        assert row["reachable"], row
        assert abs(row["offset"]) <= 0.01, row


def test_sweep_points_do_not_leak_into_each_other():
    from dgrasp.sim.move_timer import SweepContext

    ctx = SweepContext(ExperimentSpec())
    a = ctx.measure(0, 0.2)
    ctx.measure(1, -0.3)
    b = ctx.measure(0, 0.2)
    assert {k: v for k, v in a.items() if k != "ik_time_wall"} == {k: v for k, v in b.items() if k != "ik_time_wall"}


def test_a_moving_base_is_left_out_of_the_sweep():
    """The t_pose table is the arm's relative to its base (its key has no base, so any spec of that key may
    build the cached table): a spec whose base drives measures what the fixed base measures."""
    from dgrasp.sim.move_timer import SweepContext

    driving = ExperimentSpec.model_validate({"base": {"velocity": [0, 0.1], "start": [0, -0.2], "stop_at": 5}})
    fixed, moving = SweepContext(ExperimentSpec()).measure(0, 0.1), SweepContext(driving).measure(0, 0.1)
    assert moving["reachable"], moving
    assert {k: v for k, v in fixed.items() if k != "ik_time_wall"} == {
        k: v for k, v in moving.items() if k != "ik_time_wall"
    }


def test_static_grasp_across_the_belt(ik):
    spec = ExperimentSpec()
    yaw = -np.pi / 2
    q_pre = ik.solve((0.6, 0.0, spec.arm.hover), yaw, np.asarray(PANDA.ready)).q
    outcomes = []
    for y in np.linspace(0.4, -0.4, 9):
        with World(spec) as world:
            world.carrier.update = lambda t: None  # belt stopped
            world.arm.reset(q_pre)
            world.client.resetBasePositionAndOrientation(world.object, [0.6, y, grasp_height(spec)], [0, 0, 0, 1])
            world.run_until(world.t + 0.2, world.step)
            outcomes.append(moves.grasp_static(world, ik, spec, q_pre, (0.6, y), yaw, hold=1.0))
    assert [o.success for o in outcomes] == [True] * 9, [o.reason for o in outcomes]
    assert max(o.slip for o in outcomes) < 0.001


def test_a_lifted_object_is_no_longer_carried(ik):
    spec = with_overrides(ExperimentSpec(), ["path.speed=0.3"])
    yaw = -np.pi / 2
    q_pre = ik.solve((0.6, 0.0, spec.arm.hover), yaw, np.asarray(PANDA.ready)).q
    with World(spec) as world:
        running = world.carrier.update
        world.carrier.update = lambda t: None
        world.arm.reset(q_pre)
        world.client.resetBasePositionAndOrientation(world.object, [0.6, 0.1, grasp_height(spec)], [0, 0, 0, 1])
        world.run_until(world.t + 0.2, world.step)
        assert moves.grasp_static(world, ik, spec, q_pre, (0.6, 0.1), yaw, hold=0.2).success
        world.carrier.update = running  # the belt runs again under the lifted cube
        before = world.object_state().position
        world.run_until(world.t + 1.0, world.step)
        after = world.object_state().position
    assert np.linalg.norm(after[:2] - before[:2]) < 0.001


SPEED_PROFILES = {
    "step up": ["path.profile.type=step", "path.profile.at=0.8", "path.profile.to=0.3"],
    "step down": ["path.speed=0.3", "path.profile.type=step", "path.profile.at=0.8", "path.profile.to=0.1"],
    "ramp": ["path.profile.type=ramp", "path.profile.at=0.5", "path.profile.to=0.3", "path.profile.duration=0.5"],
    "stop and go": ["path.profile.type=stop_and_go", "path.profile.run_s=0.8", "path.profile.stop_s=0.4"],
    "segments": ["path.profile.type=segments", "path.profile.length=0.2", "path.profile.count=4"],
    "random": ["path.profile.type=random", "path.profile.rate=1.5", "path.profile.low=0.05", "path.profile.high=0.3"],
    "modulated": ["path.profile.type=modulated", "path.profile.amplitude=0.5", "path.profile.period=1.5"],
    "circle, step": ["path.type=circular", "path.profile.type=step", "path.profile.at=1", "path.profile.to=0.2"],
    "sinusoid, step": ["path.type=sinusoidal", "path.profile.type=step", "path.profile.at=1", "path.profile.to=0.2"],
    "turned belt, step": ["path.angle=30", "path.profile.type=step", "path.profile.at=1"],
}


@pytest.mark.parametrize("name", list(SPEED_PROFILES))
def test_the_measured_speed_follows_the_profile(name):
    """The object, carried by contact only, moves at the profile's speed within 2 % away from the instants of
    change (measured over 50 ms windows; where the carrier stands, within 2 % of the top speed)."""
    from dgrasp.trial.trace import away_from_changes

    start = [] if "circle" in name else ["path.start_distance=0.7"]
    spec = with_overrides(ExperimentSpec(), [*start, *SPEED_PROFILES[name]])
    frame = trace(spec, 3.0)
    assert frame["t"].iloc[-1] == pytest.approx(3.0, abs=0.01)
    assert len(frame.attrs["changes"]) >= 1  # the profile did change within the trace
    keep = away_from_changes(frame) & np.isfinite(frame["speed"])
    ref, measured = frame["speed_ref"][keep], frame["speed"][keep]
    assert keep.sum() > 0.5 * len(frame)
    allowed = 0.02 * np.maximum(ref, 0.1 * frame["speed_ref"].max())
    worst = (np.abs(measured - ref) / allowed).max()
    assert worst <= 1.0, f"measured speed off the profile by {worst * 2:.2f} % at worst"


def test_a_turned_belt_carries_the_cube_along_its_angle():
    spec = with_overrides(ExperimentSpec(), ["path.angle=150", "path.x=0.5", "path.start_distance=0.4"])
    frame = trace(spec, 3.0)
    vx, vy = (np.polyfit(frame["t"], frame[c], 1)[0] for c in ("x", "y"))
    assert np.degrees(np.arctan2(vy, vx)) == pytest.approx(150, abs=0.2)
    assert np.hypot(vx, vy) == pytest.approx(0.1, rel=0.005)
    dev = np.hypot(frame["x"] - frame["x_ref"], frame["y"] - frame["y_ref"])
    assert dev.max() < 0.002


def test_arm_contacts_name_what_arm_touches_names():
    spec = ExperimentSpec()
    with World(spec) as world:
        world.carrier.update = lambda t: None
        world.arm.reset(world.model.ready, opening=0.0)
        world.client.performCollisionDetection()
        assert world.arm_contacts() == {}
        hand = world.arm.ee_pose()[0]  # between the closed fingers: the cube is in both of them
        world.client.resetBasePositionAndOrientation(world.object, list(hand), [0, 0, 0, 1])
        world.client.resetBasePositionAndOrientation(
            world.carrier.body, [hand[0], hand[1], hand[2] + 0.1], [0, 0, 0, 1]
        )
        world.client.performCollisionDetection()
        touched = world.arm_contacts()
        assert set(touched) >= {world.object, world.carrier.body}
        for body in (world.object, world.carrier.body, world.table):
            assert touched.get(body, "") == world.arm_touches(body)


@pytest.mark.parametrize("name", ["panda", "fetch"])
def test_the_fingertip_depth_is_the_urdfs(name):
    """RobotModel.fingertip_depth (what the tracking controller's meeting height keeps above an object's top) is
    where the fingers' collision hulls end below the grasp frame, pointing down at the ready pose (m)."""
    from dgrasp.sim.arm import Arm, new_client
    from dgrasp.sim.robots import robot_model

    model = robot_model(name)
    client = new_client()
    try:
        arm = Arm(client, model)
        arm.reset(model.ready)
        ee = client.getLinkState(arm.body, arm.ee)[0][2]
        tips = [client.getAABB(arm.body, j)[0][2] for j in arm.fingers]
        assert max(ee - z for z in tips) == pytest.approx(model.fingertip_depth, abs=2e-4)
    finally:
        client.disconnect()
