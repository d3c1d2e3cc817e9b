"""Loading a spec: read the file, apply `--set` overrides, validate, and turn pydantic's errors into one line."""

from __future__ import annotations

import copy
import math
import re
import reprlib
import types
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Union, get_args, get_origin

from pydantic import BaseModel, ValidationError

from dgrasp.spec.path_section import PATH_MODELS
from dgrasp.spec.profile_section import PROFILE_MODELS
from dgrasp.spec.schema import ExperimentSpec
from dgrasp.spec.types import SpecError
from dgrasp.spec.yamlio import dump_yaml, parse_yaml

MAX_SPEC_BYTES = 256 * 1024  # a spec is a few hundred bytes; YAML parsing is ~1 s per MB


def read_spec_file(path: str | Path) -> dict:
    """Read a spec file into a plain dict (not yet validated); files over MAX_SPEC_BYTES, and files that hold no
    keys (empty, only comments, `---` or `null`: every default would run silently), are refused."""
    p = Path(path)
    if not p.exists():
        raise SpecError(str(p), "", "no such file")
    if p.is_dir():
        raise SpecError(str(p), "", "is a directory; expected a YAML spec file")
    if not p.is_file():
        raise SpecError(str(p), "", "is not a regular file")
    if p.stat().st_size > MAX_SPEC_BYTES:
        raise SpecError(str(p), "", f"{p.stat().st_size} bytes; a spec file is at most {MAX_SPEC_BYTES} bytes")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(str(p), "", f"cannot be read ({exc.__class__.__name__})") from None
    data = parse_yaml(text, str(p))
    if data is None or data == {}:  # an empty file, only comments, `---`, `null` or `{}`
        raise SpecError(str(p), "", "holds no keys (empty or only comments); a spec names at least its `name`")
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
    value = parse_yaml(raw, source, key) if raw.strip() else None
    if isinstance(value, dict):
        raise SpecError(source, key, "the value must be a scalar or a list, not a mapping")
    parts = key.split(".")
    out = copy.deepcopy(data)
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
    """'section', 'value' or 'unknown' for a dotted key of the schema (path keys of any path type, profile keys of
    any profile type, optional sections such as path.pose)."""
    models: list[Any] = [ExperimentSpec]
    for part in parts:
        fields = [m.model_fields[part] for m in models if part in m.model_fields]
        if not fields:
            return "unknown"
        if part == "path" and models == [ExperimentSpec]:
            models = list(PATH_MODELS.values())
            continue
        models = [m for f in fields for m in section_models(f.annotation)]
        if not models:
            return "value" if part == parts[-1] else "unknown"
    return "section"


def section_models(annotation: Any) -> list[type[BaseModel]]:
    """The section models a field's annotation allows: the model itself, or the models of a union (Annotated and
    Optional unwrapped)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    if getattr(annotation, "__metadata__", None) is not None or get_origin(annotation) in (Union, types.UnionType):
        return [m for a in get_args(annotation) for m in section_models(a)]
    return []


REMOVED = {  # keys that once existed: a clear error instead of "unknown key"
    "planner.ik_solvers": "removed: IK solves run one after another and each is charged (planner.compute_time); "
    "delete the key",
}


def _check_removed(data: dict, source: str) -> None:
    for dotted, why in REMOVED.items():
        node: Any = data
        for part in dotted.split("."):
            node = node.get(part, _MISSING) if isinstance(node, dict) else _MISSING
        if node is not _MISSING:
            raise SpecError(source, dotted, why)


_MISSING = object()


SECTIONS = {  # what a cached resource depends on, by use: the one list of each
    "resources": ("robot", "sim", "scene", "arm", "object", "planner"),  # IK, planning arm, t_pose table
    "reach": ("robot", "scene", "arm", "object", "path", "planner"),  # whether a path comes within reach
}


def sections_json(spec: ExperimentSpec, use: str) -> str:
    """The spec reduced to the sections that `use` depends on (defaults elsewhere), as canonical JSON: a cache key
    under which settings that differ only in other sections share the resource."""
    keep = spec.model_dump(include=set(SECTIONS[use]))
    return ExperimentSpec.model_validate(keep).model_dump_json()


def validate_spec(data: dict, source: str) -> ExperimentSpec:
    """Validate a spec dict; raise SpecError naming `source`, the dotted key and what is allowed."""
    _check_removed(data, source)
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
    if len(loc) >= 2 and loc[0] == "path" and loc[1] in tuple(PATH_MODELS):
        del loc[1]
    if len(loc) >= 3 and loc[:2] == ["path", "profile"] and loc[2] in tuple(PROFILE_MODELS):
        del loc[2]
    key = ".".join(loc)
    msg = item + err["msg"]
    family = ("profile", PROFILE_MODELS) if loc[-1:] == ["profile"] else ("path", PATH_MODELS)
    if err["type"] == "extra_forbidden":
        msg = "unknown key" + _allowed_keys(loc, data)
    elif err["type"] == "union_tag_invalid":
        msg = f"unknown {family[0]} type {_short(err['input'].get('type'))}; allowed: {', '.join(tuple(family[1]))}"
        key = f"{key}.type" if family[0] == "profile" else "path.type"
    elif err["type"] == "union_tag_not_found":
        msg = f"missing; allowed: {', '.join(tuple(family[1]))}"
        key = f"{key}.type"
    elif err["type"] == "value_error":
        msg = msg.removeprefix("Value error, ")
        head, colon, rest = msg.partition(": ")
        if colon and re.fullmatch(r"[a-z_]+(\.[a-z_]+)+", head):
            key, msg = head, rest
    elif "input" in err and not isinstance(err["input"], dict | list):
        msg = f"{msg} (got {_short(err['input'])})"
    return SpecError(source, key, msg)


def _short(value: Any) -> str:
    """A bounded repr for messages (an alias bomb or a long string stays one short line)."""
    return _REPR.repr(value)


_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 80
_REPR.maxlong = 4300  # an integer in full: SpecError shows a long one to 6 digits (dgrasp.spec.types.LONG_NUMBER)


def _allowed_keys(loc: list[str], data: Any) -> str:
    model: Any = ExperimentSpec
    for part in loc[:-1]:
        field = model.model_fields.get(part)
        if field is None:
            return ""
        if part == "path":
            tag = data.get("path", {}).get("type", "linear") if isinstance(data, dict) else "linear"
            model = PATH_MODELS.get(tag)
        elif part == "profile" and model in PATH_MODELS.values():
            profile = data.get("path", {}).get("profile", {}) if isinstance(data, dict) else {}
            model = PROFILE_MODELS.get(profile.get("type") if isinstance(profile, dict) else None)
        else:
            model = field.annotation
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            return ""
    return "; allowed: " + ", ".join(model.model_fields)


def load_spec(path: str | Path, overrides: Sequence[str] = ()) -> ExperimentSpec:
    """Load, override and validate a spec file. Raises SpecError (file, dotted key, what is allowed).

    A relative planner.tpose_table is made absolute: from the file, against the file's folder; from --set,
    against the current folder."""
    data = _absolute_table(read_spec_file(path), Path(path).parent)
    for assignment in overrides:
        data = apply_override(data, assignment)
        if assignment.partition("=")[0].strip() == "planner.tpose_table":
            data = _absolute_table(data, Path.cwd())
    source = str(path) if not overrides else f"{path} (with --set)"
    spec = validate_spec(data, source)
    check_optional_extras(spec, source)
    return spec


def _absolute_table(data: dict, base: Path) -> dict:
    planner = data.get("planner")
    table = planner.get("tpose_table") if isinstance(planner, dict) else None
    if not isinstance(table, str) or table == "auto" or not table.strip() or Path(table).is_absolute():
        return data
    return {**data, "planner": {**planner, "tpose_table": str((base / table).absolute())}}


def spec_to_yaml(spec: ExperimentSpec) -> str:
    """The resolved spec as YAML; loading it back gives an equal spec."""
    return dump_yaml(_plain(spec.model_dump(mode="python")))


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
