"""The paper's published numbers and its geometry, and the test that says whether a run is like for like.

A run is compared with the paper only when its resolved spec (spec.yaml, with the row's grid values on top) has the
paper's geometry; a t_pose sweep only when it has the paper's sweep geometry. Everything else is dgrasp's own.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

PAPER_SPEED = 0.1  # the paper's belt speed (m/s)
PAPER_PATH = "linear"
PAPER_DIRECTION = -1  # the belt runs towards −y
PAPER_START_Y = 0.4  # where the object is first seen (m): 0.4 m upstream of y = 0
PAPER_BELT_X = 0.6  # the belt's centre line (m)
PAPER_HOVER = 0.5  # pre-grasp height above the table (m)
PAPER_PREGRASP = (0.6, 0.0)  # pre-grasp (x, y) in the table frame (m)
PAPER_SWEEP_Y = (0.4, -0.4)  # the t_pose sweep's first and last y (m)


@dataclass(frozen=True)
class Reference:
    """A published number to compare against: `value` in `unit`, optionally a range (low, high), at `speed` (m/s)."""

    value: float
    unit: str
    who: str
    where: str
    low: float | None = None
    high: float | None = None
    speed: float | None = None

    @property
    def citation(self) -> str:
        return f"{self.who}, {self.where}"


PAPER = MappingProxyType(  # the published numbers dgrasp is compared with, in one place
    {
        "t_pose_mean": Reference(2.92, "s", "Dosi et al.", "Fig. 4 (text and published raw CSV)"),
        "offset_mean": Reference(0.118, "s", "Dosi et al.", "Fig. 5 (text and published raw CSV)"),
        "ik_time": Reference(0.094, "s", "Dosi et al.", "Fig. 6"),
        "grasp_time": Reference(7.2, "s", "Dosi et al.", "Fig. 7", speed=PAPER_SPEED),
        "success": Reference(0.96, "", "Dosi et al.", "results text (24/25 trials)", speed=PAPER_SPEED),
        "peer_success": Reference(0.90, "", "Akinola et al.", "IROS 2021", low=0.87, high=0.93, speed=0.05),
        "peer_grasp_time": Reference(8.3, "s", "Akinola et al.", "IROS 2021", speed=0.05),
    }
)
PAPER_TRIALS = (24, 25)  # the paper's successes and trials at 0.1 m/s

GEOMETRY_TEXT = (
    f"a {PAPER_PATH} belt at x = {PAPER_BELT_X:g} m running towards −y at {PAPER_SPEED:g} m/s, the object first seen "
    f"at y = {PAPER_START_Y:g} m ({PAPER_START_Y:g} m upstream), the pre-grasp pose {PAPER_HOVER:g} m above "
    f"({PAPER_PREGRASP[0]:g}, {PAPER_PREGRASP[1]:g})"
)
SWEEP_TEXT = (
    f"the pre-grasp pose {PAPER_HOVER:g} m above ({PAPER_PREGRASP[0]:g}, {PAPER_PREGRASP[1]:g}), y from "
    f"{PAPER_SWEEP_Y[0]:g} to {PAPER_SWEEP_Y[1]:g} m"
)
MISSING = object()
PAPER_BASE = [0.0, 0.0]  # base.velocity (m/s) and base.start (m): the paper's base stands still


def lookup(spec: Mapping[str, Any] | None, key: str, values: Mapping[str, Any] | None = None) -> Any:
    """The value of dotted `key`: from `values` (grid values) if there, else from the nested `spec`; else MISSING."""
    if values is not None and key in values:
        return values[key]
    node: Any = spec
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return MISSING
        node = node[part]
    return node


def same(value: Any, expected: float | Sequence[float]) -> bool:
    """True when `value` (a number or a list of numbers) equals `expected` to 1e-9."""
    try:
        if isinstance(expected, Sequence):
            return len(value) == len(expected) and all(same(v, e) for v, e in zip(value, expected, strict=True))
        return math.isclose(float(value), float(expected), abs_tol=1e-9)
    except (TypeError, ValueError):
        return False


def _shown(value: Any) -> str:
    if value is MISSING:
        return "not recorded"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_shown(v) for v in value) + "]"
    return str(value)


def _check(key: str, value: Any, expected: Any, out: list[str]) -> None:
    """Append 'key=value (paper: expected)' to `out` when `value` is not `expected`."""
    ok = value == expected if isinstance(expected, str) else same(value, expected)
    if not ok:
        out.append(f"{key}={_shown(value)} (paper: {_shown(expected)})")


def start_y(spec: Mapping[str, Any] | None, values: Mapping[str, Any] | None = None) -> Any:
    """Where a linear or sinusoidal path starts (m): path.start_y, or start_distance upstream of y = 0."""
    y = lookup(spec, "path.start_y", values)
    if y is not MISSING and y is not None:
        return y
    distance, direction = lookup(spec, "path.start_distance", values), lookup(spec, "path.direction", values)
    if distance is MISSING or direction is MISSING:
        return MISSING
    try:
        return -float(direction) * float(distance)
    except (TypeError, ValueError):
        return MISSING


def layout_differences(
    spec: Mapping[str, Any] | None, values: Mapping[str, Any] | None = None, absent: str = "spec.yaml not recorded"
) -> list[str]:
    """How a setting's layout (everything of the paper's geometry except the speed) differs from the paper's.

    `spec` is the run's resolved spec (spec.yaml); `values` the setting's grid values by dotted key. An empty list
    means the paper's layout. Keys the spec does not record count as different ('not recorded'); no spec at all
    gives [`absent`] (the Source says whether it is not recorded or corrupt).
    """
    if spec is None:
        return [absent]
    out: list[str] = []
    path = lookup(spec, "path.type", values)
    _check("path.type", path, PAPER_PATH, out)
    if path == PAPER_PATH:
        _check("path.x", lookup(spec, "path.x", values), PAPER_BELT_X, out)
        _check("path.direction", lookup(spec, "path.direction", values), PAPER_DIRECTION, out)
        _check("path start y", start_y(spec, values), PAPER_START_Y, out)
    _check("arm.hover", lookup(spec, "arm.hover", values), PAPER_HOVER, out)
    _check("arm.pregrasp", lookup(spec, "arm.pregrasp", values), PAPER_PREGRASP, out)
    for key in ("base.velocity", "base.start"):  # the paper's base stands still; a spec without `base` is fixed
        value = lookup(spec, key, values)
        _check(key, PAPER_BASE if value is MISSING else value, PAPER_BASE, out)
    return out


def geometry_differences(
    spec: Mapping[str, Any] | None, values: Mapping[str, Any] | None = None, absent: str = "spec.yaml not recorded"
) -> list[str]:
    """How a setting differs from the paper's geometry, speed included; empty means like for like."""
    out = layout_differences(spec, values, absent)
    _check("path.speed", lookup(spec, "path.speed", values), PAPER_SPEED, out)
    return out


def sweep_differences(
    spec: Mapping[str, Any] | None, ys: Sequence[float], absent: str = "spec.yaml not recorded"
) -> list[str]:
    """How a t_pose sweep (its spec and its y values, m) differs from the paper's sweep; empty means like for like
    (no spec: [`absent`])."""
    if spec is None:
        return [absent]
    out: list[str] = []
    _check("arm.hover", lookup(spec, "arm.hover"), PAPER_HOVER, out)
    _check("arm.pregrasp", lookup(spec, "arm.pregrasp"), PAPER_PREGRASP, out)
    span = [ys[0], ys[-1]] if len(ys) else MISSING
    _check("y from, to", span, PAPER_SWEEP_Y, out)
    return out
