"""The spec reference: every key with its default, what it allows and what it means, as a markdown table.

docs/spec.md embeds the table between markers; `make docs` regenerates it and a test keeps the two equal.
"""

from __future__ import annotations

from typing import Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel

from dgrasp import registry
from dgrasp.spec.path_section import PATH_MODELS
from dgrasp.spec.profile_section import PROFILE_MODELS
from dgrasp.spec.schema import ExperimentSpec

_BOUNDS = (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤"))


def reference() -> list[dict]:
    """Every spec key with its default, allowed values and meaning; path keys once per distinct definition."""
    rows: list[dict] = []

    def walk(model: type[BaseModel], prefix: str) -> None:
        for name, field in model.model_fields.items():
            ann = field.annotation
            if prefix == "" and name == "path":
                rows.extend(_path_rows())
            elif isinstance(ann, type) and issubclass(ann, BaseModel):
                walk(ann, f"{prefix}{name}.")
            else:
                rows.append(_row(f"{prefix}{name}", field))

    walk(ExperimentSpec, "")
    return rows


def _path_rows() -> list[dict]:
    """path.type, then each path key once per distinct definition, tagged with the path types that have it; the
    profile's keys (path.profile.*) tagged with the profile types, and the pose's (path.pose.*)."""
    rows = [_choice_row("path.type", PATH_MODELS, "linear", "Path shape; selects which path keys apply.")]
    rows += _tagged_rows("path", PATH_MODELS, skip=("profile", "pose"))
    rows.append(
        _choice_row(
            "path.profile.type", PROFILE_MODELS, "constant", "Speed profile after the first observation (see below)."
        )
    )
    rows += _tagged_rows("path.profile", PROFILE_MODELS)
    pose = PATH_MODELS["linear"].model_fields["pose"]
    rows.append({**_row("path.pose", pose), "types": ["linear", "sinusoidal"], "universe": len(PATH_MODELS)})
    pose_model = next(a for a in get_args(pose.annotation) if isinstance(a, type) and issubclass(a, BaseModel))
    rows += [
        {**_row(f"path.pose.{name}", field), "types": None, "universe": 0}
        for name, field in pose_model.model_fields.items()
    ]
    return rows


def _choice_row(key: str, models: dict, default: str, description: str) -> dict:
    return {
        "key": key,
        "types": None,
        "universe": 0,
        "default": default,
        "allowed": " \\| ".join(models),
        "description": description,
    }


def _tagged_rows(prefix: str, models: dict, skip: tuple[str, ...] = ()) -> list[dict]:
    """Each key of a family of models once per distinct definition, tagged with the models' names that have it."""
    rows: list[dict] = []
    for tag, sub in models.items():
        for sub_name, sub_field in sub.model_fields.items():
            if sub_name == "type" or sub_name in skip:
                continue
            row = {**_row(f"{prefix}.{sub_name}", sub_field), "universe": len(models)}
            same = next((r for r in rows if {**r, "types": None} == {**row, "types": None}), None)
            if same:
                same["types"].append(tag)
            else:
                rows.append({**row, "types": [tag]})
    return rows


def reference_markdown() -> str:
    """The spec reference as a markdown table (docs/spec.md embeds it; a test keeps the two equal)."""
    lines = ["| key | default | allowed | meaning |", "|---|---|---|---|"]
    for row in reference():
        key = f"`{row['key']}`"
        if row["types"] and len(row["types"]) < row.get("universe", len(PATH_MODELS)):
            key += f" ({', '.join(row['types'])})"
        default = "`auto`" if row["default"] == "auto" else f"`{row['default']}`"
        lines.append(f"| {key} | {default} | {row['allowed']} | {row['description']} |")
    return "\n".join(lines) + "\n"


def _row(key: str, field: Any) -> dict:
    default = field.default
    if isinstance(default, tuple):
        default = list(default)
    extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
    allowed = (
        _registry_text(extra["registry"]) if "registry" in extra else allowed_text(field.annotation, field.metadata)
    )
    return {"key": key, "types": None, "default": default, "allowed": allowed, "description": field.description or ""}


def _registry_text(kind: str) -> str:
    """The built-in names of a registry kind as choices (dgrasp.registry): fields whose values it defines."""
    names = " \\| ".join(registry.BUILTIN[kind])
    return names + (' \\| "module:Class"' if kind in registry.IMPORTABLE else "")


def allowed_text(annotation: Any, metadata: list | tuple = ()) -> str:
    """What a field allows, from its annotation: bounds of numbers, choices of literals, null, a pair, a path.

    Each member of a union contributes (`≥ 0, ≤ 50 \\| auto \\| path`), so no alternative is lost.
    """
    own = _bounds(metadata)
    if any(getattr(m, "pattern", None) for m in metadata):
        return "letters, digits, _ . - (a letter or digit first), ≤ 80 characters"
    members = get_args(annotation) if get_origin(annotation) in (Union, _union_type()) else (annotation,)
    parts = [p for p in (_member_text(m) for m in members) if p]
    if own and len(members) == 1:
        parts = [own]
    return " \\| ".join(dict.fromkeys(parts))


def _member_text(annotation: Any) -> str:
    if annotation is type(None):
        return "null"
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return "a section"
    if get_origin(annotation) is Literal:
        return " \\| ".join(str(a) for a in get_args(annotation))
    if annotation is str:
        return "a file path"
    if annotation in (int, float):
        return "an integer" if annotation is int else "a number"
    if get_origin(annotation) is tuple:
        inner = [_member_text(a) for a in get_args(annotation)]
        if len(set(inner)) == 1:
            return (
                f"{len(inner)} × ({inner[0]})"
                if inner[0] not in ("a number", "an integer")
                else f"{len(inner)} numbers"
            )
        return f"[{', '.join(inner)}]"
    if getattr(annotation, "__metadata__", None) is not None:
        meta = _flatten(annotation)
        pattern = next((m.pattern for m in meta if getattr(m, "pattern", None)), None)
        if pattern:
            return "letters, digits, _ . - (a letter or digit first), ≤ 80 characters"
        return _bounds(meta) or _member_text(get_args(annotation)[0])
    return ""


def _flatten(annotation: Any) -> list:
    """The metadata of an Annotated type and of the Annotated types inside it."""
    out, stack = [], [annotation]
    while stack:
        a = stack.pop()
        for meta in getattr(a, "__metadata__", ()):
            out.extend([meta, *getattr(meta, "metadata", ())])
        stack.extend(a for a in get_args(a) if getattr(a, "__metadata__", None) is not None)
    return out


def _bounds(metadata) -> str:
    found: dict[str, str] = {}
    for meta in metadata:
        for attr, op in _BOUNDS:
            value = getattr(meta, attr, None)
            if value is not None:
                found[op] = f"{op} {value}"
    return ", ".join(found[op] for _, op in _BOUNDS if op in found)


def _union_type():
    import types

    return types.UnionType
