"""YAML as dgrasp reads it: YAML 1.2 scalars (1e3 is a float, `no` is a string) and no duplicate keys."""

from __future__ import annotations

import re
from typing import Any

import yaml

from dgrasp.spec.types import SpecError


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


MAX_DEPTH = 12  # nesting of mappings and lists; a spec needs 3
MAX_FLOW_DEPTH = 64  # brackets deeper than this are refused before parsing (PyYAML is quadratic in them)


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML text strictly; raise SpecError naming `source` and the line (or the nesting, if too deep)."""
    if _flow_depth(text) > MAX_FLOW_DEPTH:
        raise SpecError(source, "", f"nested too deeply (a spec has at most {MAX_DEPTH} levels)")
    try:
        data = yaml.load(text, Loader=_StrictLoader)
    except RecursionError:
        raise SpecError(source, "", f"nested too deeply (a spec has at most {MAX_DEPTH} levels)") from None
    except _DuplicateKey as exc:
        line = exc.problem_mark.line + 1 if exc.problem_mark else "?"
        raise SpecError(source, "", f"line {line}: {exc.problem}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SpecError(source, "", f"{where}not valid YAML ({problem})") from None
    _height(data, source, 0, {}, set())
    return data


def _flow_depth(text: str) -> int:
    """The deepest nesting of [ and { outside quotes (a quick upper bound, before the parser sees the text)."""
    depth = deepest = 0
    quote = ""
    for ch in text:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def _height(node: Any, source: str, depth: int, memo: dict[int, int], active: set[int]) -> int:
    """Levels of nesting below `node` (at `depth`); SpecError beyond MAX_DEPTH or for an alias inside itself.
    Aliased nodes are measured once (memo), so an alias bomb costs no more than its text."""
    if not isinstance(node, dict | list):
        return 0
    key = id(node)
    if key in active:
        raise SpecError(source, "", "an alias refers to itself")
    if key not in memo:
        if depth >= MAX_DEPTH:
            raise SpecError(source, "", f"nested too deeply (a spec has at most {MAX_DEPTH} levels)")
        active.add(key)
        children = node.values() if isinstance(node, dict) else node
        memo[key] = 1 + max((_height(c, source, depth + 1, memo, active) for c in children), default=0)
        active.discard(key)
    if depth + memo[key] > MAX_DEPTH:
        raise SpecError(source, "", f"nested too deeply (a spec has at most {MAX_DEPTH} levels)")
    return memo[key]
