"""The moving base (issue 22): its odometry against calculus, the spec's refusals, the resting object, the platform
that carries the arm, the robot frame's predictions, and whole trials from a driving base."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dgrasp.motion.odometry import BaseMotion
from dgrasp.motion.paths import from_spec
from dgrasp.planning.interception import ARRIVE_TOL, arrival_time
from dgrasp.predict import PathPredictor
from dgrasp.predict.frame import RobotFrame
from dgrasp.spec import ExperimentSpec, load_spec
from dgrasp.trial.run import run_trial
from tests.limits import A_TOL, V_TOL

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "experiments"


@pytest.mark.parametrize("stop_at", [None, 2.0])
def test_base_odometry_integrates_its_velocity_and_keeps_its_acceleration_limit(stop_at):
    base = BaseMotion((0.08, -0.06), (-0.2, 0.1), stop_at, accel=0.4)
    t = np.linspace(-1.0, 3.0, 400_001)
    offset, velocity = base.offset(t), base.velocity_at(t)
    numeric = np.gradient(offset, t, axis=0)
    assert np.abs(numeric - velocity).max() < 1e-6
    accel = np.linalg.norm(np.gradient(velocity, t, axis=0), axis=1)
    assert accel.max() <= 0.4 * (1 + 1e-4)
    assert np.allclose(base.offset(0.0), (-0.2, 0.1)) and np.allclose(base.velocity_at(0.0), (0.08, -0.06))
    assert np.allclose(velocity[t < base.start_time], 0.0)
    if stop_at is not None:
        assert np.allclose(velocity[t >= stop_at], 0.0)
        assert np.allclose(offset[t >= stop_at], offset[-1])


def test_the_cli_refuses_a_colliding_base_in_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "run"
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "cli.py"),
            "evaluate",
            str(EXPERIMENTS / "mobile.yaml"),
            "--set",
            "base.stop_at=8",
            "--trials",
            "1",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "mobile.yaml" in lines[0] and "base.velocity" in lines[0], result.stderr
    assert "Traceback" not in result.stderr and not out.exists()


def test_a_static_path_stays_put_within_its_spread():
    spec = ExperimentSpec.model_validate({"path": {"type": "static", "position": [0.6, 0.05], "spread": 0.04}})
    rng = np.random.default_rng(3)
    starts = np.array([from_spec(spec.path, 0.0, rng).position(0.0) for _ in range(200)])
    assert np.abs(starts - (0.6, 0.05)).max() <= 0.04 and np.abs(starts - (0.6, 0.05)).max() > 0.03
    path = from_spec(spec.path, 0.1, None)
    assert np.allclose(path.position(np.array([-0.5, 0.0, 7.0])), (0.6, 0.05))
    assert np.allclose(path.velocity(np.array([0.0, 3.0])), 0.0)


@pytest.mark.sim
def test_the_resting_object_sits_still_and_the_platform_carries_the_arm_on_its_odometry():
    from dgrasp.trial.env import Env

    spec = load_spec(EXPERIMENTS / "mobile.yaml")
    with Env(spec, reuse=False) as env:
        env.reset(0)
        world, lag, tilt = env.world, 0.0, 0.0
        start = world.object_state().position
        while world.t < 1.5:
            env.step()
            pos, orn = world.client.getBasePositionAndOrientation(world.arm.body)
            lag = max(lag, float(np.linalg.norm(np.array(pos) - world.platform.pivot(world.t))))
            tilt = max(tilt, float(np.abs(world.client.getEulerFromQuaternion(orn)).max()))
        moved = np.linalg.norm(world.object_state().position - start)
        assert np.allclose(world.base.offset(world.t), (-0.35 + 0.1 * world.t, 0.0))
    assert lag < 1e-4 and tilt < 1e-3  # m, rad: the base is where its odometry says, upright
    assert moved < 1e-4  # m: the cube rests on its pad


def test_the_robot_frame_offsets_by_odometry_and_is_exact_for_a_fixed_base():
    rng = np.random.default_rng(0)
    t = np.arange(0, 1.5, 1 / 30)
    xy = np.stack([0.6 + 0 * t, 0.4 - 0.1 * t], 1) + rng.normal(0, 0.002, (len(t), 2))
    base = BaseMotion((0.1, 0.0), (-0.3, 0.0))
    plain, fixed, moving = (PathPredictor(degree=1, omega=0.0) for _ in range(3))
    fixed, moving = RobotFrame(fixed), RobotFrame(moving, base, own_headings=True)
    for ti, (x, y) in zip(t, xy, strict=True):
        plain.update(ti, x, y)
        for frame in (fixed, moving):
            frame.observe(type("Obs", (), {"t": ti, "x": x, "y": y, "yaw": 0.3})())
    ts = np.linspace(0, 4, 50)
    assert np.array_equal(fixed.predict(ts), plain.predict(ts)) and fixed.headings is None
    assert np.allclose(moving.predict(ts), plain.predict(ts) - base.offset(ts), atol=1e-15)
    assert np.allclose(moving.to_world(moving.predict(ts), ts), plain.predict(ts))
    assert np.allclose(moving.headings(ts), -math.pi / 2, atol=0.05)  # the object's own heading, not relative


def test_an_object_that_comes_to_rest_arrives_when_it_gets_there():
    def predict(ts):  # along +x at 0.1 m/s until t = 1 s, then at rest at x = 0.1
        ts = np.asarray(ts, dtype=float)
        return np.stack([0.1 * np.clip(ts, 0, 1.0), 0 * ts], -1)

    # it has arrived once within ARRIVE_TOL (1 mm) of the rest point: 10 ms before t = 1 s, to the 5 ms grid
    assert arrival_time(predict, (0.1, 0.0), 1.8, 1.5, 0.005) == pytest.approx(1.0 - ARRIVE_TOL / 0.1, abs=0.0051)
    assert arrival_time(lambda ts: predict(ts) * 0 + 0.1, (0.1, 0.1), 2.5, 1.5, 0.005) == 2.5  # at rest


@pytest.mark.sim
@pytest.mark.parametrize("controller", ["intercept", "track"])
def test_grasping_from_a_driving_base_beats_driving_stopping_then_grasping(controller):
    spec = load_spec(EXPERIMENTS / "mobile.yaml", [f"controller.type={controller}"])
    moving = run_trial(spec, 0)
    stopped = run_trial(load_spec(EXPERIMENTS / "mobile.yaml", [f"controller.type={controller}", "base.wait=true"]), 0)
    assert moving.success and stopped.success, (moving.detail, stopped.detail)
    assert moving.grasp_time < stopped.grasp_time - 0.5
    assert moving.peak_qd_ratio <= 1.02 and moving.peak_qdd_ratio <= 1.15


@pytest.mark.sim
def test_a_static_object_with_a_fixed_base_is_grasped_by_both_controllers():
    for controller in ("intercept", "track"):
        result = run_trial(load_spec(EXPERIMENTS / "static.yaml", [f"controller.type={controller}"]), 1)
        assert result.success, result.detail
        assert result.yaw_error < 1.0  # degrees: the grasp takes the resting cube's observed yaw


@pytest.mark.sim
def test_the_fetch_tracks_the_belt_while_driving_against_it():
    """The object passes the arm at 0.2 m/s. Before the Fetch had its own reference acceleration and meet horizon,
    its meet search found nothing within 2 s, or its descent overshot the grasp height by 1 cm and the cube slipped
    out during the lift (0/4)."""
    overrides = [
        "robot=fetch",
        "controller.type=track",
        "base.velocity=[0,0.1]",
        "base.start=[0,-0.2]",
        "base.stop_at=5",
    ]
    result = run_trial(load_spec(EXPERIMENTS / "paper.yaml", overrides), 2)
    assert result.success, result.detail
    assert result.peak_qd_ratio <= V_TOL and result.peak_qdd_ratio <= A_TOL, (
        result.peak_qd_ratio,
        result.peak_qdd_ratio,
    )
