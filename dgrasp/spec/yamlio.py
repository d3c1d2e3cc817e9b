"""YAML as dgrasp reads it: the YAML 1.2 core schema (1e3 is a float, `no` a string, 0o10 an octal 8), no duplicate
keys, and no YAML 1.1 reading that would change a value silently: an integer with a leading zero (YAML 1.1's octal,
010 = 8; YAML 1.2's decimal, 010 = 10) is refused with its key; `1_000`, `1:30` and `2001-12-14` are strings (the
schema then refuses them where it wants a number); `yes`/`on` are strings; `<<` and `=` are plain keys.
An explicit tag (`!!int 0b11`, `!!float 1:30`, `!local x`, `!!set`, the non-specific `!`) is refused with its key: a
spec has no use for one, and PyYAML would resolve it by YAML 1.1 rules."""

from __future__ import annotations

import re
from typing import Any

import yaml

from dgrasp.spec.types import SpecError

# The YAML 1.2 core schema's implicit scalars (yaml.org/spec/1.2.2, 10.3.2), and the one YAML 1.1 form refused.
CORE_SCALARS = {
    "tag:yaml.org,2002:null": (r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
    "tag:yaml.org,2002:bool": (r"^(?:true|True|TRUE|false|False|FALSE)$", list("tTfF")),
    "tag:yaml.org,2002:int": (r"^(?:[-+]?(?:0|[1-9][0-9]*)|0o[0-7]+|0x[0-9a-fA-F]+)$", list("-+0123456789")),
    "tag:yaml.org,2002:float": (
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$",
        list("-+0123456789."),
    ),
}
LEADING_ZERO_TAG = "tag:dgrasp,2024:leading-zero"  # 010, -007: octal in YAML 1.1, decimal in YAML 1.2
LEADING_ZERO = r"^[-+]?0[0-9]+$"


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate keys and resolves scalars by the YAML 1.2 core schema."""


class LeadingZero(str):
    """An integer written with a leading zero, kept as its text until the walk after parsing names its key."""


EXPLICIT_TAG = "tag:dgrasp,2024:explicit-tag"  # any node written with a tag (`!!int 1`, `!x {}`), refused by key


class ExplicitTag(str):
    """A node written with an explicit tag, kept as the tag's text until the walk after parsing names its key."""


def _compose_untagged(compose):
    """`compose` (a Composer method) with any explicit tag on the node replaced by EXPLICIT_TAG, its text kept."""

    def wrapped(self: _StrictLoader, anchor: str | None):
        tag = self.peek_event().tag
        node = compose(self, anchor)
        if tag is not None:
            node = yaml.ScalarNode(EXPLICIT_TAG, tag, node.start_mark, node.end_mark)
            if anchor is not None:
                self.anchors[anchor] = node
        return node

    return wrapped


for _kind in ("scalar", "sequence", "mapping"):
    _name = f"compose_{_kind}_node"
    setattr(_StrictLoader, _name, _compose_untagged(getattr(yaml.composer.Composer, _name)))


_StrictLoader.yaml_implicit_resolvers = {}
_StrictLoader.add_implicit_resolver(LEADING_ZERO_TAG, re.compile(LEADING_ZERO), list("-+0"))  # before float's
for _tag, (_rx, _first) in CORE_SCALARS.items():
    _StrictLoader.add_implicit_resolver(_tag, re.compile(_rx), _first)


def _construct_int(loader: _StrictLoader, node: yaml.ScalarNode) -> int:
    text = loader.construct_scalar(node)
    sign, digits = (-1, text[1:]) if text[0] == "-" else (1, text.lstrip("+"))
    base = 16 if digits.startswith("0x") else 8 if digits.startswith("0o") else 10
    return sign * int(digits[2:] if base != 10 else digits, base)


_StrictLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)
_StrictLoader.add_constructor(LEADING_ZERO_TAG, lambda loader, node: LeadingZero(loader.construct_scalar(node)))
_StrictLoader.add_constructor("tag:yaml.org,2002:timestamp", yaml.SafeLoader.construct_yaml_str)
_StrictLoader.add_constructor(EXPLICIT_TAG, lambda loader, node: ExplicitTag(node.value))


class _Dumper(yaml.SafeDumper):
    """SafeDumper that quotes every string a YAML 1.1 or a YAML 1.2 reader would take for another type."""


for _tag, (_rx, _first) in CORE_SCALARS.items():
    _Dumper.add_implicit_resolver(_tag, re.compile(_rx), _first)


def dump_yaml(data: Any) -> str:
    """`data` as YAML that dgrasp's reader (and a YAML 1.1 reader) loads back equal."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, allow_unicode=True)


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


def parse_yaml(text: str, source: str, key: str = "") -> Any:
    """Parse YAML text strictly; raise SpecError naming `source` and the line (or the nesting, if too deep), or the
    dotted key (below `key`, the key the text is the value of) of an integer written with a leading zero."""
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
    _no_leading_zero(data, source, key, set())
    return data


def _no_leading_zero(node: Any, source: str, key: str, seen: set[int], item: str = "") -> None:
    """SpecError at the first LeadingZero or ExplicitTag under `node` (dotted key `key`); aliased nodes are walked
    once."""
    if isinstance(node, ExplicitTag):
        tag = "!!" + node.removeprefix("tag:yaml.org,2002:") if node.startswith("tag:yaml.org,2002:") else node
        shown = tag if len(tag) <= 40 else tag[:37] + "..."
        why = "a spec takes no tags (write the plain value; quote a string that starts with !)"
        raise SpecError(source, key, f"{item}explicit YAML tag {shown}: {why}")
    if isinstance(node, LeadingZero):
        sign, digits = ("-" if node.startswith("-") else ""), node.lstrip("+-")
        octal = set(digits) <= set("01234567") and int(digits, 8) != int(digits)
        readings = (
            f"YAML 1.1 reads it as octal {sign}{int(digits, 8)}, YAML 1.2 as {sign}{int(digits)}; " if octal else ""
        )
        raise SpecError(
            source,
            key,
            f"{item}{node}: an integer with a leading zero is ambiguous ({readings}write {sign}{int(digits)}"
            + (f" or {sign}0o{digits.lstrip('0')}" if octal else "")
            + ", or quote it for a string)",
        )
    if not isinstance(node, dict | list) or id(node) in seen:
        return
    seen.add(id(node))
    if isinstance(node, dict):
        for k, v in node.items():
            if isinstance(k, LeadingZero | ExplicitTag):
                _no_leading_zero(k, source, key, seen)
            _no_leading_zero(v, source, f"{key}.{k}" if key else str(k), seen)
    else:  # a scalar item is named as pydantic names it ("item 1: "), a mapping item by its index (key[1].sub)
        for i, v in enumerate(node):
            if isinstance(v, dict | list):
                _no_leading_zero(v, source, f"{key}[{i}]", seen)
            else:
                _no_leading_zero(v, source, key, seen, f"item {i}: ")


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
