"""Every finite value the schema accepts sets up in bounded time and memory: a sweep over every numeric key of the
spec (each path type, profile type, the base, the camera, the tracking controller) with tiny and huge finite
values, alone and with the keys they interact with. A value is either refused with its key or validated, described
(`dgrasp validate`'s derived values) and turned into its motion (path, profile, its changes, the base) within
LIMIT_S and LIMIT_MB."""

import copy
import time
import tracemalloc
import types
from typing import Annotated, Union, get_args, get_origin

import pytest

from dgrasp.cli.describe import derived
from dgrasp.motion import paths
from dgrasp.motion.odometry import base_motion
from dgrasp.predict.configure import convergence_warning
from dgrasp.spec import SpecError, validate_spec
from dgrasp.spec.base_section import BaseSpec
from dgrasp.spec.controller_section import PlannerSpec, TrackSpec
from dgrasp.spec.object_section import ObjectSpec
from dgrasp.spec.path_section import PATH_MODELS, ROBOT_BASE_XY, PoseSpec
from dgrasp.spec.profile_section import PROFILE_MODELS
from dgrasp.spec.schema import (
    ArmSpec,
    EvaluateSpec,
    GripperSpec,
    ObserverSpec,
    PredictorSpec,
    SceneSpec,
    SimSpec,
)
from dgrasp.trial.env import trial_rng

LIMIT_S, LIMIT_MB = 0.5, 50.0
TINY, HUGE = (5e-324, 1e-300, 3e-9), (1e300, 7.3e12)
BASE = {"name": "bounded", "planner": {"horizon": 6.0}}
SECTIONS = [
    ("sim", SimSpec, {}),
    ("scene", SceneSpec, {}),
    ("arm", ArmSpec, {}),
    ("object", ObjectSpec, {}),
    ("observer", ObserverSpec, {"observer": {"type": "camera"}}),
    ("predictor", PredictorSpec, {}),
    ("planner", PlannerSpec, {}),
    ("gripper", GripperSpec, {}),
    ("evaluate", EvaluateSpec, {}),
    ("base", BaseSpec, {"base": {"velocity": [0.0, 0.05]}}),
    ("base", BaseSpec, {"base": {"velocity": [0.0, 0.05], "stop_at": 2.0}}),
    ("controller.track", TrackSpec, {"controller": {"type": "track"}}),
    *(("path", m, {"path": {"type": t}}) for t, m in PATH_MODELS.items()),
    ("path.pose", PoseSpec, {"path": {"type": "linear", "pose": {}}}),
    *(("path.profile", m, {"path": {"type": "linear", "profile": {"type": t}}}) for t, m in PROFILE_MODELS.items()),
]
# keys whose effect depends on another: each extreme value is also tried with the other at its extreme
PARTNERS = {
    "path.ramp": [("path.speed", 1e-300)],
    "path.speed": [("path.ramp", 0.0)],
    "base.velocity": [("base.stop_at", None)],
    "base.acceleration": [("base.stop_at", None)],
    "path.profile.run_s": [("path.profile.stop_s", 5e-324)],
    "path.profile.stop_s": [("path.profile.run_s", 5e-324)],
    "path.profile.duration": [("path.profile.at", 0.0)],
}


def _flat(annotation):
    origin = get_origin(annotation)
    if origin is Annotated:
        return _flat(get_args(annotation)[0])
    if origin in (Union, types.UnionType):
        return [x for a in get_args(annotation) for x in _flat(a)]
    return [annotation]


def _kind(a):
    if a in (float, int) and a is not bool:
        return a.__name__
    if get_origin(a) is tuple and any(x in (float, int) for x in _flat(get_args(a)[0])):
        return f"tuple{len(get_args(a))}"
    return None


def _values(kinds):
    out = []
    if "float" in kinds:
        out += [*TINY, *HUGE, -1e300, 0.0]
    if "int" in kinds:
        out += [0, 2**40, -(2**40)]
    if "tuple2" in kinds:
        out += [[v, v] for v in (*TINY, *HUGE)] + [[-1e300, 1e300], [1e-300, 1e300]]
    if "tuple3" in kinds:
        out += [[v, v, v] for v in (*TINY, *HUGE, -1e300)]
    return out


def _cases():
    for prefix, model, extra in SECTIONS:
        for name, field in model.model_fields.items():
            kinds = {k for a in _flat(field.annotation) if (k := _kind(a))}
            key = f"{prefix}.{name}"
            for value in _values(kinds) if kinds else ():
                yield pytest.param(key, value, extra, (), id=f"{key}={value}-{sorted(extra)}")
                for other, partner in PARTNERS.get(key, ()):
                    yield pytest.param(key, value, extra, ((other, partner),), id=f"{key}={value}+{other}={partner}")


def _merge(a, b):
    out = copy.deepcopy(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _set(data, key, value):
    *parents, last = key.split(".")
    node = data
    for part in parents:
        node = node.setdefault(part, {})
    node[last] = value


def _set_up(data):
    """What validate and a trial's set-up compute before the simulator: the spec, its derived values, the path (as
    a trial draws it), the profile's changes over the longest trial, the base's motion."""
    spec = validate_spec(data, "bounded.yaml")
    derived(spec)
    path = paths.from_spec(spec.path, rng=trial_rng(spec, 3), base=ROBOT_BASE_XY[spec.robot])
    _ = path.profile.first_change
    if path.profile.run is not None:
        path.profile.run.changes(spec.sim.max_sim_s)
    path.position([path.profile.start_time, 0.0, spec.sim.max_sim_s])
    motion = base_motion(spec)
    motion.offset([motion.start_time, 0.0, spec.sim.max_sim_s])
    convergence_warning(spec)


@pytest.mark.filterwarnings("error")  # no overflow or NaN on the way
@pytest.mark.parametrize(("key", "value", "extra", "partners"), list(_cases()))
def test_every_finite_value_is_refused_or_set_up_in_bounded_time(key, value, extra, partners):
    data = _merge(BASE, extra)
    _set(data, key, value)
    for other, partner in partners:
        _set(data, other, partner)
    tracemalloc.start()
    start = time.perf_counter()
    try:
        _set_up(data)
    except SpecError as exc:
        assert exc.key, exc  # refused, naming a key
    finally:
        elapsed = time.perf_counter() - start
        peak_mb = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
    assert elapsed < LIMIT_S and peak_mb < LIMIT_MB, f"{elapsed:.2f} s, {peak_mb:.0f} MB"


@pytest.mark.parametrize(
    ("assignments", "key"),
    [
        ({"path": {"profile": {"type": "stop_and_go", "run_s": 1e-7, "stop_s": 1e-7}}}, "path.profile.run_s"),
        ({"path": {"profile": {"type": "stop_and_go", "run_s": 0.5, "stop_s": 0.003}}}, "path.profile.stop_s"),
        ({"path": {"profile": {"type": "modulated", "period": 0.006}}}, "path.profile.period"),
        ({"base": {"velocity": [0.0, 40.0], "stop_at": 100.0}}, "base.velocity"),
        ({"base": {"velocity": [0.0, 0.2], "acceleration": 1e-5}}, "base.acceleration"),
        ({"path": {"type": "static", "ramp": 3600.0}}, "path.ramp"),
        ({"path": {"speed": 1e-3, "ramp": 1e12}}, "path.ramp"),
        ({"path": {"type": "sinusoidal", "speed": 1e-300}}, "path.speed"),
        ({"scene": {"table_x": [-0.3, 1e9]}}, "scene.table_x"),
        ({"arm": {"velocity_scale": 1e-6}}, "arm.velocity_scale"),
        ({"gripper": {"velocity": 1e-6}}, "gripper.velocity"),
        ({"controller": {"type": "track", "track": {"meet_step": 1e-9}}}, "controller.track.meet_step"),
    ],
)
def test_values_below_a_physical_minimum_are_refused_with_their_key(assignments, key):
    with pytest.raises(SpecError) as err:
        validate_spec(_merge(BASE, assignments), "bounded.yaml")
    assert err.value.key == key
