"""The experiment spec: a strict pydantic schema, a YAML loader that refuses ambiguity, and `--set` overrides.

Frames and units: the table frame has its origin on the table top under the robot base, x away from the robot,
z up; lengths in metres, times in seconds, masses in kilograms, forces in newtons, angles in degrees where a
person writes them (`start_angle`) and radians per second for angular rates (`omega`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, Strict, ValidationError, field_validator, model_validator

Num = Annotated[float, Strict(), Field(allow_inf_nan=False)]
Pos = Annotated[Num, Field(gt=0)]
NonNeg = Annotated[Num, Field(ge=0)]
Int = Annotated[int, Strict()]
Pair = tuple[Num, Num]


class SpecError(ValueError):
    """A spec that cannot be used: `source` is the file (or option), `key` the dotted key at fault."""

    def __init__(self, source: str, key: str, message: str):
        self.source, self.key, self.message = source, key, message
        super().__init__(f"{source}: {key}: {message}" if key else f"{source}: {message}")


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SimSpec(_Section):
    rate_hz: Annotated[Num, Field(ge=60, le=2000)] = Field(240.0, description="Physics step rate (Hz).")
    max_sim_s: Annotated[Num, Field(gt=0, le=600)] = Field(
        40.0, description="Sim-time budget of one trial (s); a trial that runs longer ends as `timeout`."
    )


class SceneSpec(_Section):
    table_x: Pair = Field((-0.3, 1.0), description="Table extent along x in the table frame (m).")
    table_y: Pair = Field((-0.8, 0.8), description="Table extent along y in the table frame (m).")
    belt_height: Annotated[Num, Field(gt=0, le=0.3)] = Field(
        0.04, description="Height of the belt (or carrier) top surface above the table (m)."
    )
    belt_width: Annotated[Num, Field(gt=0, le=1.0)] = Field(0.2, description="Width of the linear belt (m).")

    @model_validator(mode="after")
    def _ordered(self) -> SceneSpec:
        for name in ("table_x", "table_y"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"{name} must be [low, high] with low < high, got [{lo}, {hi}]")
        return self


class ArmSpec(_Section):
    pregrasp: Pair = Field((0.6, 0.0), description="(x, y) of the pre-grasp pose in the table frame (m).")
    hover: Annotated[Num, Field(gt=0.05, le=0.8)] = Field(
        0.5, description="Pre-grasp height of the grasp point above the table (m); the paper's 0.5 m."
    )
    lift_height: Annotated[Num, Field(gt=0.02, le=0.5)] = Field(0.15, description="Lift after grasping (m).")
    ik_tol: Annotated[Num, Field(gt=0, le=0.01)] = Field(
        1e-4, description="IK answers whose forward-kinematics error exceeds this are unreachable (m)."
    )
    velocity_scale: Annotated[Num, Field(gt=0, le=1)] = Field(
        1.0, description="Fraction of the robot's joint velocity limits used by trajectories."
    )
    acceleration_scale: Annotated[Num, Field(gt=0, le=1)] = Field(
        1.0, description="Fraction of the robot's joint acceleration limits used by trajectories."
    )
    torso_height: Annotated[Num, Field(ge=0, le=0.38615)] = Field(
        0.0, description="Fixed torso lift of the Fetch (m); ignored by the Panda."
    )


class ObjectSpec(_Section):
    shape: Literal["cube"] = Field("cube", description="Object shape.")
    size: Annotated[Num, Field(gt=0.01, le=0.1)] = Field(0.05, description="Cube edge length (m).")
    mass: Annotated[Num, Field(gt=0, le=5)] = Field(0.1, description="Object mass (kg).")
    friction: Annotated[Num, Field(gt=0, le=2)] = Field(0.8, description="Lateral friction coefficient.")


class _PathBase(_Section):
    speed: Pos = Field(0.1, description="Speed along the path (m/s).")
    ramp: NonNeg = Field(
        0.0, description="Time to ramp the carrier from rest to `speed` before observation starts (s)."
    )


class LinearPathSpec(_PathBase):
    type: Literal["linear"] = "linear"
    ramp: NonNeg = Field(
        0.25, description="Time to ramp the carrier from rest to `speed` before observation starts (s)."
    )
    x: Num = Field(0.6, description="Belt centre line, x in the table frame (m).")
    start_y: Num | None = Field(
        None, description="Where the object is at the first observation, y (m); null: start_distance upstream of y = 0."
    )
    start_distance: Annotated[Num, Field(ge=0, le=1)] = Field(
        0.4, description="With start_y null, the start is this far upstream of y = 0: y = −direction × distance (m)."
    )
    direction: Literal[1, -1] = Field(-1, description="Direction of motion along y: +1 or -1.")

    @property
    def y0(self) -> float:
        """The start y (m): start_y, or start_distance upstream of y = 0."""
        return self.start_y if self.start_y is not None else -self.direction * self.start_distance


class SinusoidalPathSpec(LinearPathSpec):
    type: Literal["sinusoidal"] = "sinusoidal"  # type: ignore[assignment]
    amplitude: Annotated[Num, Field(gt=0, le=0.3)] = Field(0.08, description="Lateral amplitude in x (m).")
    frequency: Annotated[Num, Field(gt=0, le=5)] = Field(0.25, description="Lateral oscillation (Hz).")
    ramp: NonNeg = Field(
        0.5, description="Time to ramp the carrier from rest to `speed` before observation starts (s)."
    )


class CircularPathSpec(_PathBase):
    type: Literal["circular"] = "circular"
    center: Pair = Field((0.6, 0.0), description="Circle centre (x, y) in the table frame (m).")
    radius: Annotated[Num, Field(gt=0.02, le=0.5)] = Field(0.15, description="Circle radius (m).")
    start_angle: Num = Field(90.0, description="Start angle, from +x towards +y (degrees).")
    direction: Literal[1, -1] = Field(1, description="+1 counter-clockwise seen from above, -1 clockwise.")
    ramp: NonNeg = Field(
        0.5, description="Time to ramp the carrier from rest to `speed` before observation starts (s)."
    )


PathSpec = Annotated[LinearPathSpec | SinusoidalPathSpec | CircularPathSpec, Field(discriminator="type")]


class ObserverSpec(_Section):
    type: Literal["ground_truth", "camera"] = Field("ground_truth", description="How the object is seen.")
    rate_hz: Annotated[Num, Field(gt=0, le=240)] = Field(30.0, description="Observation rate (Hz).")
    noise_std: Annotated[Num, Field(ge=0, le=0.05)] = Field(
        0.0, description="Gaussian noise on each observed coordinate (m, standard deviation)."
    )
    camera: Literal["side", "head"] = Field("side", description="Camera preset of observer.type camera.")
    eye: tuple[Num, Num, Num] | None = Field(None, description="Camera position (m); null: the preset's.")
    target: tuple[Num, Num, Num] | None = Field(None, description="Point the camera looks at (m); null: the preset's.")
    fov: Annotated[Num, Field(gt=5, lt=150)] = Field(60.0, description="Camera vertical field of view (degrees).")
    width: Annotated[Int, Field(ge=32, le=1920)] = Field(320, description="Camera image width (px).")
    height: Annotated[Int, Field(ge=24, le=1080)] = Field(240, description="Camera image height (px).")
    frame_s: Annotated[Num, Field(ge=0, le=1)] = Field(
        0.03, description="Sim time charged per camera frame under planner.compute_time: model (s)."
    )


class PredictorSpec(_Section):
    degree: int | tuple[int, int] = Field(
        1, description="Polynomial degree of the RLS features (0–4): one for both axes, or [degree_x, degree_y]."
    )
    omega: Annotated[Num, Field(ge=0, le=50)] | Literal["auto", "path"] = Field(
        "auto",
        description="Angular frequency of the cos/sin features (rad/s); 0 drops them; auto estimates it.",
    )
    oscillation: Literal["both", "x", "y", "circle"] = Field(
        "both",
        description="Where the cos/sin pair goes: both axes (the paper's), x or y only, or one rotating pair "
        "shared by x and y (a circle).",
    )
    lam: Annotated[Num, Field(gt=0, le=1)] = Field(1.0, description="RLS forgetting factor λ, 0 < λ ≤ 1.")
    delta: Annotated[Num, Field(gt=0)] = Field(1e8, description="Initial covariance P(0) = δ·I.")
    converge_tol: Annotated[Num, Field(gt=0, le=0.1)] = Field(
        0.002, description="Converged when the predicted path moves less than this between updates (m)."
    )
    min_observations: Annotated[Int, Field(ge=3, le=1000)] = Field(
        10, description="Observations before convergence may be declared."
    )
    horizon: Annotated[Num, Field(gt=0, le=30)] = Field(
        1.5, description="Convergence is judged on the prediction from now to this far ahead (s)."
    )
    converge_std: Annotated[Num, Field(gt=0, le=0.1)] | None = Field(
        0.003,
        description="Converged also needs the prediction's standard error (from the fit's covariance and residuals) "
        "below this over the horizon (m); null: the paper's test alone.",
    )

    @field_validator("degree", mode="before")
    @classmethod
    def _degree(cls, value: Any) -> int | tuple[int, int]:
        def ok(v: Any) -> bool:
            return isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 4

        if ok(value):
            return value
        if isinstance(value, list | tuple) and len(value) == 2 and all(ok(v) for v in value):
            return (value[0], value[1])
        raise ValueError(f"predictor.degree: must be an integer 0–4 or a pair [degree_x, degree_y], got {value!r}")


class PlannerSpec(_Section):
    horizon: Annotated[Num, Field(gt=0, le=120)] = Field(30.0, description="Planning timeline length (s).")
    dt: Annotated[Num, Field(gt=0, le=1)] = Field(0.01, description="Planning timeline step (s).")
    k: Annotated[Int, Field(ge=1, le=256)] = Field(8, description="IK candidates sampled per plan.")
    spacing: Annotated[Num, Field(gt=0, le=0.5)] = Field(
        0.02, description="Distance between consecutive candidates along the predicted path (m)."
    )
    ik_timeout: Annotated[Num, Field(gt=0, le=5)] = Field(0.05, description="IK time limit per candidate, m (s).")
    ik_solver: Literal["pybullet", "trac_ik"] = Field(
        "pybullet", description="IK solver: PyBullet's, or TRAC-IK (optional extra .[tracik]); both verified by FK."
    )
    ik_solvers: Annotated[Int, Field(ge=1, le=64)] = Field(
        4,
        description="Kinematic solvers in the IK pool; candidates are solved in batches of this size.",
    )
    tpose_table: Literal["auto"] | str = Field(
        "auto", description="t_pose table: a tpose.csv path, or auto (find or build a cached one)."
    )
    compute_time: Literal["model", "measured"] = Field(
        "model",
        description="Charge compute to the sim clock by a fixed model (deterministic) or by wall time.",
    )
    ik_call_s: Annotated[Num, Field(ge=0, le=1)] = Field(
        0.002, description="Sim time charged per IK call under compute_time: model (s)."
    )
    plan_call_s: Annotated[Num, Field(ge=0, le=1)] = Field(
        0.005,
        description="Sim time charged per planning pass (fit + timeline) under compute_time: model (s).",
    )
    margin: Annotated[Num, Field(ge=0, le=5)] = Field(
        0.05, description="Slack required between the arm's arrival and the object's (s)."
    )
    refine_arrival: Annotated[bool, Strict()] = Field(
        True,
        description="Keep observing during the approach and re-time the close to the latest predicted arrival "
        "(false: close at the planned time, as in the paper).",
    )


class GripperSpec(_Section):
    max_opening: Annotated[Num, Field(gt=0, le=0.2)] = Field(0.08, description="Finger opening when open (m).")
    velocity: Annotated[Num, Field(gt=0, le=1)] = Field(
        0.1, description="Closing speed of the opening (m/s); t_gripper = (max_opening − size)/velocity."
    )
    force: Annotated[Num, Field(gt=0, le=200)] = Field(30.0, description="Force per finger (N).")


class EvaluateSpec(_Section):
    trials: Annotated[Int, Field(ge=1, le=100000)] = Field(25, description="Trials per evaluation.")
    start_jitter: Annotated[Num, Field(ge=0, le=0.2)] = Field(
        0.02, description="Uniform jitter of the start along the path, ± this (m)."
    )


class ExperimentSpec(_Section):
    name: Annotated[str, Strict(), Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", max_length=80)] = Field(
        "experiment", description="Name of the study; the default run folder is results/<name>/<command>/."
    )
    seed: Annotated[Int, Field(ge=0, lt=2**32)] = Field(0, description="Base seed; trial i uses (seed, i).")
    robot: Literal["panda", "fetch"] = Field("panda", description="Robot model.")
    sim: SimSpec = SimSpec()
    scene: SceneSpec = SceneSpec()
    arm: ArmSpec = ArmSpec()
    object: ObjectSpec = ObjectSpec()
    path: PathSpec = LinearPathSpec()
    observer: ObserverSpec = ObserverSpec()
    predictor: PredictorSpec = PredictorSpec()
    planner: PlannerSpec = PlannerSpec()
    gripper: GripperSpec = GripperSpec()
    evaluate: EvaluateSpec = EvaluateSpec()

    @model_validator(mode="before")
    @classmethod
    def _linear_by_default(cls, data: Any) -> Any:
        if isinstance(data, dict) and isinstance(data.get("path"), dict) and "type" not in data["path"]:
            data = {**data, "path": {"type": "linear", **data["path"]}}
        return data

    @model_validator(mode="after")
    def _consistent(self) -> ExperimentSpec:
        if self.gripper.max_opening <= self.object.size:
            raise ValueError(f"gripper.max_opening: must exceed object.size = {self.object.size} m")
        limits = {"x": self.scene.table_x, "y": self.scene.table_y}
        for key, axis, (a, b) in _path_extent(self.path, self.object.size):
            lo, hi = limits[axis]
            if a < lo or b > hi:
                raise ValueError(
                    f"{key}: the path spans {axis} in [{a:.3f}, {b:.3f}] m, outside the table "
                    f"scene.table_{axis} = [{lo}, {hi}]"
                )
        px, py = self.arm.pregrasp
        if not (limits["x"][0] <= px <= limits["x"][1] and limits["y"][0] <= py <= limits["y"][1]):
            raise ValueError("arm.pregrasp: must lie over the table")
        return self


def _path_extent(path, size: float):
    """Yield (dotted key, axis, (min, max)) of the table area the path's object occupies (m)."""
    h = size / 2
    if path.type == "circular":
        cx, cy = path.center
        r = path.radius + h
        yield "path.center", "x", (cx - r, cx + r)
        yield "path.center", "y", (cy - r, cy + r)
        return
    amp = path.amplitude if path.type == "sinusoidal" else 0.0
    ramp_start = path.y0 - path.direction * path.speed * path.ramp / 2  # where the carrier starts from rest
    key = "path.start_y" if path.start_y is not None else "path.start_distance"
    yield "path.x", "x", (path.x - amp - h, path.x + amp + h)
    yield key, "y", (min(path.y0, ramp_start) - h, max(path.y0, ramp_start) + h)


# ---------------------------------------------------------------------------------------------------------
# YAML: YAML 1.2 scalars (1e3 is a float, `no` is a string) and no duplicate keys.


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate keys and resolves scalars as YAML 1.2 does."""


_StrictLoader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag not in ("tag:yaml.org,2002:bool", "tag:yaml.org,2002:float")]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
    ),
    list("-+0123456789."),
)


class _DuplicateKey(yaml.MarkedYAMLError):
    pass


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen: dict[Any, Any] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise _DuplicateKey(None, None, f"duplicate key {key!r}", key_node.start_mark)
        seen[key] = True
    return loader.construct_mapping(node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML text strictly; raise SpecError naming `source` and the line."""
    try:
        return yaml.load(text, Loader=_StrictLoader)
    except _DuplicateKey as exc:
        line = exc.problem_mark.line + 1 if exc.problem_mark else "?"
        raise SpecError(source, "", f"line {line}: {exc.problem}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SpecError(source, "", f"{where}not valid YAML ({problem})") from None


# ---------------------------------------------------------------------------------------------------------
# Loading and overrides.


def read_spec_file(path: str | Path) -> dict:
    """Read a spec file into a plain dict (not yet validated)."""
    p = Path(path)
    if not p.exists():
        raise SpecError(str(p), "", "no such file")
    if p.is_dir():
        raise SpecError(str(p), "", "is a directory; expected a YAML spec file")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(str(p), "", f"cannot be read ({exc.__class__.__name__})") from None
    data = parse_yaml(text, str(p))
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise SpecError(str(p), "", f"the top level must be a mapping of keys, got {type(data).__name__}")
    return data


def apply_override(data: dict, assignment: str) -> dict:
    """A copy of `data` with one `dotted.key=value` assignment applied; the value is parsed as YAML."""
    source = f"--set {assignment}"
    key, sep, raw = assignment.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise SpecError(source, key, "expected KEY=VALUE with a dotted key, e.g. path.speed=0.3")
    value = parse_yaml(raw, source) if raw.strip() else None
    if isinstance(value, dict):
        raise SpecError(source, key, "the value must be a scalar or a list, not a mapping")
    parts = key.split(".")
    out = _deepcopy(data)
    node = out
    for i, part in enumerate(parts[:-1]):
        prefix = ".".join(parts[: i + 1])
        child = node.get(part)
        if child is None:
            kind = _kind(parts[: i + 1])
            if kind != "section":
                raise SpecError(
                    source,
                    prefix,
                    "is a value, not a section" if kind == "value" else "is not a spec section",
                )
            child = node[part] = {}
        elif not isinstance(child, dict):
            raise SpecError(source, prefix, "is a value, not a section")
        node = child
    node[parts[-1]] = value
    return out


def _kind(parts: Sequence[str]) -> str:
    """'section', 'value' or 'unknown' for a dotted key of the schema (path keys of any path type)."""
    models: list[Any] = [ExperimentSpec]
    for part in parts:
        fields = [m.model_fields[part] for m in models if part in m.model_fields]
        if not fields:
            return "unknown"
        if part == "path" and models == [ExperimentSpec]:
            models = list(_PATH_MODELS.values())
            continue
        models = [
            f.annotation for f in fields if isinstance(f.annotation, type) and issubclass(f.annotation, BaseModel)
        ]
        if not models:
            return "value" if part == parts[-1] else "unknown"
    return "section"


def _deepcopy(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _deepcopy(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_deepcopy(v) for v in data]
    return data


def validate_spec(data: dict, source: str) -> ExperimentSpec:
    """Validate a spec dict; raise SpecError naming `source`, the dotted key and what is allowed."""
    try:
        return ExperimentSpec.model_validate(data)
    except ValidationError as exc:
        raise _spec_error(exc, source, data) from None


def _spec_error(exc: ValidationError, source: str, data: Any) -> SpecError:
    err = exc.errors(include_url=False)[0]
    loc, item = [], ""
    for part in err["loc"]:
        if isinstance(part, int):
            item = f"item {part}: "
            break
        if re.fullmatch(r"[A-Za-z_]\w*", str(part)):  # skip pydantic's union-member tags
            loc.append(str(part))
    if len(loc) >= 2 and loc[0] == "path" and loc[1] in _PATH_TAGS:
        del loc[1]
    key = ".".join(loc)
    msg = item + err["msg"]
    if err["type"] == "extra_forbidden":
        msg = "unknown key" + _allowed_keys(loc, data)
    elif err["type"] == "union_tag_invalid":
        msg = f"unknown path type {err['input'].get('type')!r}; allowed: {', '.join(_PATH_TAGS)}"
        key = "path.type"
    elif err["type"] == "value_error":
        msg = msg.removeprefix("Value error, ")
        head, colon, rest = msg.partition(": ")
        if colon and re.fullmatch(r"[a-z_]+(\.[a-z_]+)+", head):
            key, msg = head, rest
    elif "input" in err and not isinstance(err["input"], dict | list):
        msg = f"{msg} (got {err['input']!r})"
    return SpecError(source, key, msg)


_PATH_TAGS = ("linear", "sinusoidal", "circular")


def _allowed_keys(loc: list[str], data: Any) -> str:
    model: Any = ExperimentSpec
    for part in loc[:-1]:
        field = model.model_fields.get(part)
        if field is None:
            return ""
        if part == "path":
            tag = data.get("path", {}).get("type", "linear") if isinstance(data, dict) else "linear"
            model = _PATH_MODELS.get(tag)
        else:
            model = field.annotation
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            return ""
    return "; allowed: " + ", ".join(model.model_fields)


_PATH_MODELS = {"linear": LinearPathSpec, "sinusoidal": SinusoidalPathSpec, "circular": CircularPathSpec}


def load_spec(path: str | Path, overrides: Sequence[str] = ()) -> ExperimentSpec:
    """Load, override and validate a spec file. Raises SpecError (file, dotted key, what is allowed)."""
    data = read_spec_file(path)
    for assignment in overrides:
        data = apply_override(data, assignment)
    source = str(path) if not overrides else f"{path} (with --set)"
    spec = validate_spec(data, source)
    check_optional_extras(spec, source)
    return spec


def spec_to_yaml(spec: ExperimentSpec) -> str:
    """The resolved spec as YAML; loading it back gives an equal spec."""
    return yaml.safe_dump(_plain(spec.model_dump(mode="python")), sort_keys=False, allow_unicode=True)


def _plain(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _plain(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [_plain(v) for v in data]
    if isinstance(data, float) and math.isfinite(data) and data == int(data) and abs(data) < 1e15:
        return float(data)
    return data


def with_overrides(spec: ExperimentSpec, assignments: Sequence[str], source: str = "--grid") -> ExperimentSpec:
    """A copy of a validated spec with dotted assignments applied and validated again."""
    data = _plain(spec.model_dump(mode="python", exclude_unset=True))
    for assignment in assignments:
        data = apply_override(data, assignment)
    return validate_spec(data, source)


def check_optional_extras(spec: ExperimentSpec, source: str) -> None:
    """A spec that asks for an optional extra that is not installed is bad input (SpecError)."""
    import importlib.util

    if spec.planner.ik_solver == "trac_ik" and importlib.util.find_spec("pytracik") is None:
        raise SpecError(source, "planner.ik_solver", 'trac_ik needs the optional extra: pip install -e ".[tracik]"')


def reference() -> list[dict]:
    """Every spec key with its default, allowed values and meaning; path keys once per distinct definition."""
    rows: list[dict] = []

    def walk(model: type[BaseModel], prefix: str) -> None:
        for name, field in model.model_fields.items():
            ann = field.annotation
            if prefix == "" and name == "path":
                rows.append(
                    {
                        "key": "path.type",
                        "types": None,
                        "default": "linear",
                        "allowed": " \\| ".join(_PATH_MODELS),
                        "description": "Path shape; selects which path keys apply.",
                    }
                )
                for tag, sub in _PATH_MODELS.items():
                    for sub_name, sub_field in sub.model_fields.items():
                        if sub_name == "type":
                            continue
                        row = _row(f"path.{sub_name}", sub_field)
                        same = next((r for r in rows if {**r, "types": None} == {**row, "types": None}), None)
                        if same:
                            same["types"].append(tag)
                        else:
                            rows.append({**row, "types": [tag]})
            elif isinstance(ann, type) and issubclass(ann, BaseModel):
                walk(ann, f"{prefix}{name}.")
            else:
                rows.append(_row(f"{prefix}{name}", field))

    walk(ExperimentSpec, "")
    return rows


def reference_markdown() -> str:
    """The spec reference as a markdown table (README.md embeds it; a test keeps the two equal)."""
    lines = ["| key | default | allowed | meaning |", "|---|---|---|---|"]
    for row in reference():
        key = f"`{row['key']}`"
        if row["types"] and len(row["types"]) < len(_PATH_MODELS):
            key += f" ({', '.join(row['types'])})"
        default = "`auto`" if row["default"] == "auto" else f"`{row['default']}`"
        lines.append(f"| {key} | {default} | {row['allowed']} | {row['description']} |")
    return "\n".join(lines) + "\n"


def _row(key: str, field: Any) -> dict:
    bounds = []
    for meta in _metadata(field):
        for attr, op in (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤")):
            value = getattr(meta, attr, None)
            if value is not None:
                bounds.append(f"{op} {value}")
    default = field.default
    if isinstance(default, tuple):
        default = list(default)
    return {
        "key": key,
        "types": None,
        "default": default,
        "allowed": ", ".join(bounds) or _choices(field.annotation),
        "description": field.description or "",
    }


def _metadata(field: Any) -> list:
    out = list(field.metadata)
    ann = field.annotation
    stack = [ann]
    while stack:
        a = stack.pop()
        out.extend(getattr(a, "__metadata__", ()))
        stack.extend(getattr(a, "__args__", ()))
    return out


def _choices(annotation: Any) -> str:
    from typing import get_args, get_origin

    args = get_args(annotation)
    if get_origin(annotation) is Literal:
        return " \\| ".join(str(a) for a in args)
    lits = [a for a in args if get_origin(a) is Literal]
    return " \\| ".join(str(v) for lit in lits for v in get_args(lit))
