"""`--grid KEY=V1,V2,...`: the settings of one batch, the cross product of every grid option over a spec.

Values are YAML, separated by commas, or by semicolons when any is given (a comma inside [...] or {...} belongs
to the value): `predictor.degree=[0,1];[1,1]` and `predictor.degree=[0,1],[1,1]` are the same two values. Keys
that vary together are paired: `path.direction,arm.pregrasp=-1,[0.7,0.3];1,[0.7,-0.3]` gives two points, one per
';', each with a value for every key. A grid over `path.type` switches the path model: the path keys the new type
does not have are dropped, the rest kept. Two values that are equal (0.2 and 2e-1), or two points that resolve to
the same setting, are an error. A batch holds at most MAX_SETTINGS (10,000) settings, counted before any value is
read, so a grid of a million points is refused at once.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from dgrasp.spec import PATH_MODELS, ExperimentSpec, SpecError, apply_override, parse_yaml, validate_spec
from dgrasp.spec import check_optional_extras as _check_extras

NOT_GRID_KEYS = {"evaluate.trials": "use --trials to set the trials per setting"}
MAX_SETTINGS = 10_000  # settings in one batch (the product of the grid's axes); a larger grid is refused


@dataclass(frozen=True)
class GridPoint:
    """One setting of a batch: the resolved spec and the grid assignments that made it."""

    spec: ExperimentSpec
    values: dict = field(default_factory=dict)

    @functools.cached_property
    def config_hash(self) -> str:
        """The setting's identity: a hash of its resolved spec, evaluate.trials excluded."""
        return spec_hash(self.spec)

    def label(self) -> str:
        return " ".join(f"{k}={_text(v)}" for k, v in self.values.items()) or "(the spec as given)"


def spec_hash(spec: ExperimentSpec) -> str:
    """12 hex digits of the SHA-256 of the resolved spec (evaluate.trials excluded: it does not change a trial)."""
    data = spec.model_dump(mode="json", exclude={"evaluate": {"trials"}})
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:12]


def split_values(raw: str) -> list[str]:
    """Split a grid value list at top-level separators (';' if any, else ','), not inside brackets or quotes."""
    parts = _split_at(raw, ";")
    return parts if len(parts) > 1 else _split_at(raw, ",")


def parse_axis(option: str, seen: Sequence[str]) -> tuple[tuple[str, ...], list[tuple]]:
    """One `--grid` option as (keys, points): `KEY=V1,V2,...` gives one key and a 1-tuple per value, paired keys
    `K1,K2=A1,A2;B1,B2` a tuple per ';'. Raises SpecError naming the option."""
    head, sep, raw = option.partition("=")
    keys, source = tuple(k.strip() for k in head.split(",")), f"--grid {option}"
    if not sep or not all(keys) or not raw.strip():
        raise SpecError(source, head.strip(), "expected KEY=V1,V2,... e.g. path.speed=0.1,0.2")
    for key in keys:
        if key in NOT_GRID_KEYS:
            raise SpecError(source, key, f"cannot be a grid key; {NOT_GRID_KEYS[key]}")
        if key in seen or keys.count(key) > 1:
            raise SpecError(source, key, "given twice")
    texts = axis_texts(option)
    if any(not t.strip() for t in texts):
        raise SpecError(source, keys[0], "an empty value; expected KEY=V1,V2,... e.g. path.speed=0.1,0.2")
    points, first = [], {}
    for i, text in enumerate(texts):
        point = _point(text, keys, source)
        j = first.setdefault(tuple(_canonical(v) for v in point), i)
        if j != i:
            same = "value" if len(keys) == 1 else "point"
            raise SpecError(source, keys[0], f"{texts[j].strip()} and {text.strip()} are the same {same}")
        points.append(point)
    return keys, points


def axis_texts(option: str) -> list[str]:
    """The value texts of one `--grid` option, unparsed (one per value, or per ';' of paired keys)."""
    head, _, raw = option.partition("=")
    return split_values(raw) if "," not in head else _split_at(raw, ";")


def check_grid_size(grid: Sequence[str]) -> int:
    """The number of settings `grid` crosses into, counted before any value is read; raises SpecError naming
    the grid when it exceeds MAX_SETTINGS."""
    sizes = [len(axis_texts(option)) for option in grid]
    total = math.prod(sizes)
    if total > MAX_SETTINGS:
        axes = " × ".join(f"{n:,}" for n in sizes)
        raise SpecError(
            "--grid",
            grid[0].partition("=")[0].strip(),
            f"{axes} = {total:,} settings; one batch holds at most {MAX_SETTINGS:,}: split the grid into batches",
        )
    return total


def check_set_and_grid(sets: Sequence[str], grid: Sequence[str]) -> None:
    """A key given by `--set` and by `--grid` (or one inside the other's section) is an error: the grid's values
    would replace the --set silently. Raises SpecError naming the grid option and the key."""
    given = {s.partition("=")[0].strip(): s for s in sets}
    for option in grid:
        for key in (k.strip() for k in option.partition("=")[0].split(",")):
            for other, assignment in given.items():
                if key and (other == key or other.startswith(key + ".") or key.startswith(other + ".")):
                    raise SpecError(
                        f"--grid {option}",
                        key,
                        f"also given as --set {assignment}; the grid's values would replace it: give the key once",
                    )


def load_for_grid(path, sets: Sequence[str], grid: Sequence[str]) -> ExperimentSpec:
    """The spec a batch's grid varies: the file with its --set options, refused when a key is given by both (see
    check_set_and_grid). A spec complete only with a grid key (object.index, which object.shape random_urdf
    requires, under a grid over object.index) is completed with the grid's first value of it."""
    from dgrasp.spec import load_spec

    check_set_and_grid(sets, grid)
    check_grid_size(grid)
    try:
        return load_spec(path, sets)
    except SpecError as exc:
        axes = [parse_axis(option, []) for option in grid]
        first = {k: row for keys, rows in axes for k, row in zip(keys, rows[0], strict=True)}
        if exc.key not in first:
            raise
        return load_spec(path, [*sets, f"{exc.key}={_text(first[exc.key])}"])


def _point(text: str, keys: tuple[str, ...], source: str) -> tuple:
    """One point of an axis: its value (YAML) for each key; paired keys take comma-separated values."""
    parts = [text] if len(keys) == 1 else _split_at(text, ",")
    if len(parts) != len(keys) or any(not part.strip() for part in parts):
        raise SpecError(source, keys[0], f"{text.strip()!r}: expected one value per key, {len(keys)} comma-separated")
    return tuple(parse_yaml(part, source, key) for part, key in zip(parts, keys, strict=True))


def _split_at(raw: str, sep: str) -> list[str]:
    """`raw` split at top-level `sep` (not inside brackets or quotes)."""
    depth, quote, parts, current = 0, "", [], []
    for ch in raw:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == sep and depth == 0:
            parts.append("".join(current))
            current = []
            continue
        current.append(ch)
    parts.append("".join(current))
    return parts


def _canonical(v):
    """A hashable key under which equal grid values meet: numbers by value (0.2 and 2e-1), lists and mappings
    item by item, a boolean never equal to a number."""
    if _number(v):
        return ("number", v)  # 2 == 2.0 and their hashes agree; float() of a 400-digit int would overflow
    if isinstance(v, list | tuple):
        return ("list", tuple(_canonical(x) for x in v))
    if isinstance(v, dict):
        return ("map", tuple(sorted((str(k), _canonical(x)) for k, x in v.items())))
    return (type(v).__name__, v)


def _number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _text(value) -> str:
    return value if isinstance(value, str) else json.dumps(value)


def grid_points(spec: ExperimentSpec, grid: Sequence[str]) -> list[GridPoint]:
    """The cross product of `--grid` options over `spec` (one point when there is no grid), each validated."""
    check_grid_size(grid)
    axes: list[tuple[tuple[str, ...], list[tuple]]] = []
    for option in grid:
        axes.append(parse_axis(option, [k for keys, _ in axes for k in keys]))
    points, seen = [], {}
    for combo in itertools.product(*(rows for _, rows in axes)):
        values = {k: v for (keys, _), row in zip(axes, combo, strict=True) for k, v in zip(keys, row, strict=True)}
        point = GridPoint(point_spec(spec, values), values)
        if point.config_hash in seen:
            raise SpecError("--grid", "", f"{seen[point.config_hash].label()} and {point.label()} are the same setting")
        seen[point.config_hash] = point
        points.append(point)
    return points


def point_spec(spec: ExperimentSpec, values: dict) -> ExperimentSpec:
    """`spec` with grid assignments applied (a path.type value switches the path model) and validated."""
    if not values:
        return spec
    source = "--grid " + " ".join(f"{k}={_text(v)}" for k, v in values.items())
    data = json.loads(spec.model_dump_json(exclude_unset=True))
    new_type = values.get("path.type")
    if isinstance(new_type, str) and new_type in PATH_MODELS and new_type != spec.path.type:
        keep = PATH_MODELS[new_type].model_fields
        data["path"] = {**{k: v for k, v in data.get("path", {}).items() if k in keep}, "type": new_type}
    for key, value in values.items():
        data = apply_override(data, f"{key}={_text(value)}")
    point = validate_spec(data, source)
    _check_extras(point, source)
    return point
