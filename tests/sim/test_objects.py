"""Objects beyond the cube in the simulator: every shape of the object study rests still on a stopped belt, a
reused world stays a new one for a mesh, the synthesised grasp matches the shape, a cuboid is grasped, and an
object no grasp fits is refused before the trial."""

import math

import numpy as np
import pytest
from typer.testing import CliRunner

from dgrasp import reproduce
from dgrasp.cli.app import app
from dgrasp.planning.grasp import Grasp
from dgrasp.spec import load_spec
from dgrasp.trial.run import run_trial
from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim
LINEAR = EXPERIMENTS / "linear.yaml"
SHAPES = reproduce.read_studies().objects  # the objects of the object studies: name → --set options


def test_the_study_draws_its_random_objects_by_its_seed():
    """studies.yaml says its random_urdfs are 20 of the 1000 drawn by seed 18: draw them."""
    drawn = sorted(int(i) for i in np.random.default_rng(18).choice(1000, 20, replace=False))
    indices = [int(k.split()[1]) for k in SHAPES if k.startswith("random ")]
    assert indices == drawn
    study = next(s for s in reproduce.read_studies().studies if s.out == "objects/random-linear")
    assert f"object.index={','.join(map(str, drawn))}" in study.grid


@pytest.mark.parametrize("chunk", range(3))
def test_every_study_shape_sits_still_on_a_stopped_belt(chunk):
    """Placed in its rest pose, each object moves less than 0.1 mm and turns less than 0.3° in 0.5 s on a belt
    that does not move (the carrier is never updated)."""
    from dgrasp.sim.world import World

    for name in list(SHAPES)[chunk::3]:
        with World(load_spec(LINEAR, SHAPES[name])) as world:
            before = world.object_state()
            for _ in range(120):
                world.client.stepSimulation()
            after = world.object_state()
        moved = np.linalg.norm(after.position - before.position)
        turned = abs(math.degrees(math.remainder(after.yaw - before.yaw, 2 * math.pi)))
        assert moved < 1e-4 and turned < 0.3, f"{name}: moved {moved * 1000:.3f} mm, turned {turned:.3f}°"


def test_a_restarted_world_with_a_mesh_steps_as_a_new_one():
    from dgrasp.sim.world import World
    from tests.sim.worlds import trajectory

    spec = load_spec(LINEAR, ["path.speed=0.3", *SHAPES["duck"]])
    with World(spec, start_offset=0.013) as used, World(spec, start_offset=-0.011) as new:
        trajectory(used, 600)
        used.restart(spec, start_offset=-0.011)
        np.testing.assert_array_equal(trajectory(used, 200), trajectory(new, 200))


def _probed_rod(radius: float, height: float) -> tuple[float, float]:
    """A rod (m) set upright on a floor and left to settle 1.5 s, then probed for its rest pose (sim/objects.py,
    _stable_pose): the z component of its up axis before and after the probe."""
    from dgrasp.sim.objects import _stable_pose, floor_client, quaternion_matrix

    client = floor_client()
    try:
        shape = client.createCollisionShape(client.GEOM_CYLINDER, radius=radius, height=height)
        body = client.createMultiBody(0.1, shape, -1, [0, 0, height / 2 + 0.001])
        for _ in range(360):
            client.stepSimulation()
        settled = client.getBasePositionAndOrientation(body)
        probed = _stable_pose(client, body)
    finally:
        client.disconnect()
    return float(quaternion_matrix(settled[1])[2, 2]), float(quaternion_matrix(probed[1])[2, 2])


def test_a_balance_a_spin_topples_is_not_taken_for_a_rest_pose_and_a_stable_one_is_kept():
    """A 4 mm rod 10 cm tall stands upright on the floor after settling, but a 1 rad/s spin about a horizontal axis
    (as the belt's start gives) topples it: its rest pose is lying down. A squat cylinder comes back from every spin
    and keeps its settled pose."""
    upright, probed = _probed_rod(0.002, 0.10)
    assert upright > 0.999 and abs(probed) < 0.1
    upright, probed = _probed_rod(0.02, 0.03)
    assert upright > 0.999 and probed == upright


def test_the_world_grasps_the_cuboid_across_its_narrow_side():
    from dgrasp.sim.objects import object_grasp

    grasp = object_grasp(load_spec(LINEAR, SHAPES["cuboid"]))
    assert isinstance(grasp, Grasp) and grasp.width == pytest.approx(0.03) and grasp.z == pytest.approx(0.025)
    assert abs(math.remainder(grasp.angle, math.pi)) < 1e-9


def test_a_cuboid_on_the_belt_is_grasped_at_its_yaw():
    spec = load_spec(LINEAR, ["path.speed=0.2", *SHAPES["cuboid"]])
    row = run_trial(spec, 0)
    assert row.success, (row.failure_reason, row.detail)
    assert row.yaw_error < 3.0


def test_tracking_waits_for_the_pads_to_reach_a_waisted_objects_grip():
    """random_urdf 209 is 5.6 cm wide but 2.0 cm across between the pads (its grip): timed by its width, the
    tracking hand lifted while the pads were still 2 cm short of it (0/5 at seed 4242); held centred, the pads
    touch it at its grip."""
    from dgrasp.sim.objects import object_grasp

    spec = load_spec(LINEAR, ["path.speed=0.2", *SHAPES["random 209"], "controller.type=track"])
    grasp = object_grasp(spec)
    assert grasp.grip < grasp.width - 0.03
    from dgrasp.controllers import make_controller
    from dgrasp.planning.trapezoid import gripper_close_time
    from dgrasp.trial.env import Env

    with Env(spec) as env:
        controller = make_controller(spec)
        first = env.reset(0)
        controller.reset(env.robot, first)
    g = spec.gripper
    assert controller.t_gripper == pytest.approx(gripper_close_time(g.max_opening, grasp.grip, g.velocity))
    row = run_trial(spec, 0)
    assert row.success, (row.failure_reason, row.detail)


@pytest.mark.parametrize(("index", "direction"), [(209, 1), (209, -1), (559, -1), (954, -1), (392, -1)])
def test_the_waiting_hand_closes_when_the_passing_material_allows(index, direction):
    """The intercept controller's close is timed by the material that passes its pads (dgrasp/closing.py). Timed by
    the width, as before, the pads of these four reached the object only after it had gone on, or met a wider part
    first: both trials here dropped (and 0–3 of 10 at seed 4242); a T's bar (209), a bar over a base below the
    fingertips (559), a cross (954), a block with a step (392)."""
    sets = ["path.speed=0.2", "object.shape=random_urdf", f"object.index={index}", "object.scale=0.6"]
    spec = load_spec(LINEAR, [*sets, f"path.direction={direction}"])
    for trial in range(2):
        row = run_trial(spec, trial)
        assert row.success, (trial, row.failure_reason, row.detail)


@pytest.mark.parametrize("controller", ["intercept", "track"])
def test_an_object_wider_than_the_opening_is_refused_before_the_trial(controller):
    spec = load_spec(LINEAR, ["object.shape=cuboid", "object.dims=[0.09,0.09,0.05]", f"controller.type={controller}"])
    row = run_trial(spec, 0)
    assert row.failure_reason == "ungraspable" and "exceeds the opening" in row.detail
    assert row.sim_s < 0.1  # refused before anything moved


def test_a_bad_object_key_is_one_line_naming_file_and_key(tmp_path):
    spec = tmp_path / "bad.yaml"
    spec.write_text("object: {shape: cylinder, radius: 0.02}\n")
    result = CliRunner().invoke(app, ["evaluate", str(spec), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and str(spec) in lines[0] and "object.height" in lines[0]
    assert not (tmp_path / "out").exists()


def test_a_reused_world_takes_the_grasp_of_the_trials_gripper():
    """The gripper does not shape the world, so a world is reused across a grid over it: the grasp must follow."""
    sets = ["object.shape=cuboid", "object.dims=[0.05,0.09,0.05]", "sim.max_sim_s=0.2"]  # no need to finish
    assert run_trial(load_spec(LINEAR, [*sets, "gripper.max_opening=0.08"]), 0).failure_reason != "ungraspable"
    narrow = run_trial(load_spec(LINEAR, [*sets, "gripper.max_opening=0.06"]), 0)
    assert narrow.failure_reason == "ungraspable"
