"""The Fetch: its description read back through PyBullet, its reach over the belt, a static grasp, and TRAC-IK."""

import itertools
import math
import sys

import numpy as np
import pytest

from dgrasp.spec import ExperimentSpec, with_overrides

pytestmark = pytest.mark.sim

from dgrasp.planning.plans import grasp_height  # noqa: E402
from dgrasp.sim import arm, moves  # noqa: E402
from dgrasp.sim.arm import load_robot, new_client  # noqa: E402
from dgrasp.sim.ik import IKSolver  # noqa: E402
from dgrasp.sim.robots import FETCH, PANDA, robot_model  # noqa: E402
from dgrasp.sim.world import World  # noqa: E402

TWO_PI = 2 * math.pi
# name: (origin from the parent link (m), axis, lower, upper (rad; continuous joints get ±2π), max velocity (rad/s))
TABLE = {
    "shoulder_pan_joint": ((0.1195, 0, 0.3486), "z", -1.6056, 1.6056, 1.256),
    "shoulder_lift_joint": ((0.117, 0, 0.06), "y", -1.221, 1.518, 1.454),
    "upperarm_roll_joint": ((0.219, 0, 0), "x", -TWO_PI, TWO_PI, 1.571),
    "elbow_flex_joint": ((0.133, 0, 0), "y", -2.251, 2.251, 1.521),
    "forearm_roll_joint": ((0.197, 0, 0), "x", -TWO_PI, TWO_PI, 1.571),
    "wrist_flex_joint": ((0.1245, 0, 0), "y", -2.16, 2.16, 2.268),
    "wrist_roll_joint": ((0.1385, 0, 0), "x", -TWO_PI, TWO_PI, 2.268),
}
GRIPPER_OFFSET = 0.1664
YAW = -math.pi / 2  # fingers closing across a belt along y
SPEC = with_overrides(ExperimentSpec(), ["robot=fetch"])


@pytest.fixture(scope="module")
def fetch():
    """The Fetch in a kinematic client: (client, body, joints by name, link index by name)."""
    client = new_client()
    body, joints, links = load_robot(client, FETCH)
    yield client, body, joints, links
    client.disconnect()


@pytest.fixture(scope="module")
def ik():
    solver = IKSolver(FETCH)
    yield solver
    solver.close()


@pytest.fixture(scope="module")
def q_pre(ik):
    pre = ik.solve((0.6, 0.0, SPEC.arm.hover), YAW, np.asarray(FETCH.ready))
    assert pre.success, pre
    return pre.q


def link_pose(client, body, link):
    state = client.getLinkState(body, link, computeForwardKinematics=True)
    return np.array(state[4]), np.array(client.getMatrixFromQuaternion(state[5])).reshape(3, 3)


def test_joints_limits_and_velocities_read_back_as_the_table(fetch):
    pb = arm.pb  # joint kinds (tests do not import pybullet themselves)
    joints = fetch[2]
    assert FETCH.arm_joints == tuple(TABLE)
    for name, (_, _, lower, upper, velocity) in TABLE.items():
        j = joints[name]
        assert j.kind == pb.JOINT_REVOLUTE, name
        assert (j.lower, j.upper, j.max_velocity) == pytest.approx((lower, upper, velocity), abs=1e-9), name
    assert FETCH.v_max == pytest.approx([row[4] for row in TABLE.values()])
    for name in FETCH.finger_joints:
        j = joints[name]
        assert j.kind == pb.JOINT_PRISMATIC, name
        assert (j.lower, j.upper, j.max_velocity, j.max_force) == pytest.approx((0.0, 0.05, 0.05, 60.0)), name
    assert joints["torso_lift_joint"].kind == pb.JOINT_FIXED
    assert len(FETCH.a_max) == FETCH.dof and all(a > 0 for a in FETCH.a_max)


def test_joint_origins_and_axes(fetch):
    """Each joint's origin from its parent and its axis, by FK with every joint at 0 (all link frames then align)."""
    client, body, joints, links = fetch
    for name in FETCH.arm_joints:
        client.resetJointState(body, joints[name].index, 0.0)
    names = list(TABLE)
    parents = ["torso_lift_link", *[joints[n].link_name for n in names[:-1]]]
    for name, parent in zip(names, parents, strict=True):
        (origin, axis, *_) = TABLE[name]
        child_pos, child_rot = link_pose(client, body, links[joints[name].link_name])
        parent_pos, _ = link_pose(client, body, links[parent])
        assert child_pos - parent_pos == pytest.approx(origin, abs=1e-6), name
        assert np.allclose(child_rot, np.eye(3), atol=1e-6), name
        # turning the joint turns the child about its axis: that axis stays put
        client.resetJointState(body, joints[name].index, 0.3)
        _, turned = link_pose(client, body, links[joints[name].link_name])
        client.resetJointState(body, joints[name].index, 0.0)
        k = "xyz".index(axis)
        assert turned[:, k] == pytest.approx(np.eye(3)[:, k], abs=1e-6), name
        assert not np.allclose(turned, np.eye(3), atol=1e-3), name


def test_chain_length_and_reach(fetch):
    client, body, joints, links = fetch
    for name in FETCH.arm_joints:
        client.resetJointState(body, joints[name].index, 0.0)
    # the chain from the shoulder pan to the gripper link: the origin offsets along x
    chain = sum(row[0][0] for row in list(TABLE.values())[1:]) + GRIPPER_OFFSET
    pan, _ = link_pose(client, body, links["shoulder_pan_link"])
    lift, _ = link_pose(client, body, links["shoulder_lift_link"])
    gripper, _ = link_pose(client, body, links["gripper_link"])
    reach = 0.117 + 0.219 + 0.133 + 0.197 + 0.1245 + 0.1385 + 0.1664
    assert chain == pytest.approx(reach) and reach == pytest.approx(1.0954)
    assert gripper - pan == pytest.approx((reach, 0.0, 0.06), abs=1e-6)
    assert gripper - lift == pytest.approx((reach - 0.117, 0.0, 0.0), abs=1e-6)
    # the grasp frame: at the pads' centre, z along the gripper's approach (x), y along the finger motion
    grasp, rot = link_pose(client, body, links["grasp"])
    assert grasp == pytest.approx(gripper, abs=1e-6)
    assert rot[:, 2] == pytest.approx((1, 0, 0), abs=1e-6) and rot[:, 1] == pytest.approx((0, 1, 0), abs=1e-6)


def test_torso_height_takes_effect(fetch, tmp_path, monkeypatch):
    monkeypatch.setenv("DGRASP_CACHE", str(tmp_path))
    client, body, _, links = fetch
    low, _ = link_pose(client, body, links["shoulder_pan_link"])
    raised = robot_model("fetch", 0.3)
    assert raised.urdf != FETCH.urdf and raised.base_xyz == FETCH.base_xyz
    c = new_client()
    try:
        b, _, ls = load_robot(c, raised)
        high, _ = link_pose(c, b, ls["shoulder_pan_link"])
    finally:
        c.disconnect()
    assert high - low == pytest.approx((0.0, 0.0, 0.3), abs=1e-6)
    assert robot_model("fetch", 0.0) is FETCH
    assert robot_model("panda", 0.3) is PANDA  # the Panda has no torso


def test_fingers_close_across_the_belt(ik, q_pre):
    """With the IK answer for yaw = −π/2, the finger pads face each other along world x: across a belt along y."""
    r = ik.solve((0.6, 0.1, grasp_height(SPEC)), YAW, q_pre)
    assert r.success
    ik.set_arm(r.q)
    links = {ik.client.getJointInfo(ik.body, i)[12].decode(): i for i in range(ik.client.getNumJoints(ik.body))}
    right, _ = link_pose(ik.client, ik.body, links["r_gripper_finger_link"])
    left, _ = link_pose(ik.client, ik.body, links["l_gripper_finger_link"])
    across = (right - left) / np.linalg.norm(right - left)
    assert abs(across[0]) == pytest.approx(1.0, abs=1e-4)
    _, rot = link_pose(ik.client, ik.body, ik.ee)
    assert rot[:, 2] == pytest.approx((0, 0, -1), abs=1e-3)  # approaching straight down


def test_ik_reaches_the_belt_across_y(ik, q_pre):
    for y in np.linspace(0.4, -0.4, 9):
        hover = ik.solve((0.6, y, SPEC.arm.hover), YAW, q_pre)
        low = ik.solve((0.6, y, grasp_height(SPEC)), hover.yaw, hover.q, both_yaws=False)
        assert hover.success and low.success, (y, hover.position_error, low.position_error)
        assert max(hover.position_error, low.position_error) < 1e-4


def test_static_grasp_with_the_fetch_gripper(ik, q_pre):
    outcomes, opening = [], []
    for y in (0.4, 0.0, -0.4):
        with World(SPEC) as world:
            assert world.model.name == "fetch"
            world.carrier.update = lambda t: None  # belt stopped
            world.arm.reset(q_pre)
            world.client.resetBasePositionAndOrientation(world.object, [0.6, y, grasp_height(SPEC)], [0, 0, 0, 1])
            world.run_until(world.t + 0.2, world.step)
            step = world.step

            def watched(n=1, world=world, step=step):
                step(n)
                opening.append([s[0] for s in world.client.getJointStates(world.arm.body, world.arm.fingers)])

            world.step = watched  # record the fingers every step
            outcomes.append(moves.grasp_static(world, ik, SPEC, q_pre, (0.6, y), YAW, hold=0.5))
            assert not world.arm_touches(world.carrier.body)
    assert [o.success for o in outcomes] == [True] * 3, [o.reason for o in outcomes]
    assert max(o.slip for o in outcomes) < 0.001
    fingers = np.array(opening)
    assert fingers.min() >= 0.0 and fingers.max() <= 0.05
    assert fingers[-1].sum() == pytest.approx(SPEC.object.size, abs=0.003)  # squeezing the 5 cm cube


def test_fingers_stay_within_limits_when_closing_on_nothing():
    with World(SPEC, with_object=False) as world:
        world.arm.reset(FETCH.ready)
        world.arm.set_gripper(0.0, 0.05, 60.0)
        lows = []
        for _ in range(240):
            world.step()
            lows.append(min(s[0] for s in world.client.getJointStates(world.arm.body, world.arm.fingers)))
        world.arm.set_gripper(0.05, 0.05, 60.0)
        world.run_until(world.t + 1.5)
        highs = [s[0] for s in world.client.getJointStates(world.arm.body, world.arm.fingers)]
    assert min(lows) >= -1e-4 and lows[-1] < 1e-3
    assert max(highs) <= 0.05 + 1e-4 and min(highs) > 0.049


# -- TRAC-IK ------------------------------------------------------------------------------------------------


def test_trac_ik_asked_for_without_pytracik_names_the_extra(monkeypatch):
    from dgrasp.sim import tracik

    monkeypatch.setitem(sys.modules, "pytracik", None)  # as if not installed
    with pytest.raises(
        ImportError, match=r'planner.ik_solver: trac_ik needs the optional extra: pip install -e "\.\[tracik\]"'
    ):
        tracik.TracIKSolver(FETCH)
    with pytest.raises(tracik.TracIKUnavailable):
        tracik.make_ik_solver("trac_ik", FETCH)
    assert not tracik.available()
    with pytest.raises(ValueError, match=r"planner\.ik_solver"):
        tracik.make_ik_solver("kdl", FETCH)


@pytest.mark.parametrize("model", [FETCH, PANDA], ids=lambda m: m.name)
def test_trac_ik_answers_like_pybullet_ik(model):
    pytest.importorskip("pytracik")
    from dgrasp.sim.tracik import TracIKSolver, make_ik_solver

    solver, reference = make_ik_solver("trac_ik", model), IKSolver(model)
    assert isinstance(solver, TracIKSolver)
    try:
        seed = reference.solve((0.6, 0.0, 0.5), YAW, np.asarray(model.ready)).q
        for y in (0.4, 0.0, -0.4):
            for z in (0.5, grasp_height(SPEC)):
                r = solver.solve((0.6, y, z), YAW, seed, timeout=0.1)
                assert r.success and r.position_error < 1e-4 and r.orientation_error < 1e-3, (y, z, r)
                pos, _ = reference.forward(r.q)  # the answer holds in the other solver's FK
                assert np.linalg.norm(pos - [0.6, y, z]) < 1e-4
                assert np.all(r.q >= reference.arm_lower) and np.all(r.q <= reference.arm_upper)
        far = solver.solve((1.6, 0.0, 0.1), YAW, seed, timeout=0.01)
        assert not far.success and far.position_error > 0.1 and far.wall_s < 0.1
    finally:
        solver.close()
        reference.close()


def test_the_shipped_urdf_is_the_generated_one():
    from dgrasp.sim import fetch_urdf

    assert fetch_urdf.ASSET.read_text() == fetch_urdf.fetch_urdf(0.0)
    with pytest.raises(ValueError, match="torso_height"):
        fetch_urdf.fetch_urdf(0.5)


def straight_line_capability(J: np.ndarray, a_max, direction) -> float:
    """The largest acceleration (m/s²) of the grasp frame along `direction` with its orientation held that joint
    accelerations within `a_max` give at a Jacobian J (6 × 7): J qdd = s (direction, 0), qdd over the one-dimensional
    null space, exactly (the least of max_i |qdd_i| / a_i lies where two of those lines cross)."""
    twist = np.concatenate([direction, np.zeros(3)])
    particular, null = np.linalg.pinv(J) @ twist, np.linalg.svd(J)[2][-1]
    a = np.asarray(a_max, dtype=float)
    lines = [(sign * p / ai, sign * n / ai) for p, n, ai in zip(particular, null, a, strict=True) for sign in (1, -1)]
    crossings = [(c2 - c1) / (s1 - s2) for (c1, s1), (c2, s2) in itertools.combinations(lines, 2) if s1 != s2]
    return 1.0 / min(max(c + s * z for c, s in lines) for z in (0.0, *crossings))


def test_straight_line_capability_against_an_oracle():
    J = np.hstack([np.eye(6), np.zeros((6, 1))])
    assert straight_line_capability(J, [1, 2, 3, 4, 5, 6, 7], (0, 0, 1)) == pytest.approx(3.0)
    J[2, 6] = 1.0  # joint 7 moves the frame along z too: it adds its own acceleration
    assert straight_line_capability(J, [1, 2, 3, 4, 5, 6, 7], (0, 0, 1)) == pytest.approx(10.0)


def test_the_tracking_reference_asks_no_more_than_the_fetch_gives(ik, q_pre):
    """Straight down over the belt, from the approach height to the grasp height: the Panda's 3 m/s² reference is
    6x what the Fetch's joints give, which made its servo lag, overshoot the grasp height and press the cube into
    the belt (peak_qdd_ratio up to 26)."""
    z = grasp_height(SPEC)
    caps = []
    for y in np.linspace(0.4, -0.4, 9):
        for height in (z, z + SPEC.controller.track.approach_height):
            sol = ik.solve((0.6, y, height), YAW, q_pre)
            assert sol.success, (y, height)
            caps.append(straight_line_capability(ik.jacobian(sol.q), FETCH.a_max, (0, 0, 1)))
    assert FETCH.reference_accel <= min(caps) < 0.5 * PANDA.reference_accel, (min(caps), max(caps))
