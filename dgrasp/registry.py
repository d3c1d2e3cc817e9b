"""One table of every named method a spec can choose: kind → name → "module:attribute", imported only when used.

A spec names a method by its registered name (`controller.type: track`); for kinds in IMPORTABLE it may also name
a class by its import path (`controller.type: "mypkg.ctl:MyController"`), and installed packages may add names
through the entry-point group ENTRY_POINTS[kind] (`[project.entry-points."dgrasp.controllers"]`). Adding a built-in
method is one class or function in its package and one line here.

May import: nothing from dgrasp at import time (it names modules as strings; `load` imports them when asked).
"""

from __future__ import annotations

import importlib
from functools import cache
from importlib.metadata import entry_points
from typing import Any

BUILTIN: dict[str, dict[str, str]] = {
    "path": {  # build a motion.paths.Path from a spec's path section
        "linear": "dgrasp.motion.paths:linear_path",
        "sinusoidal": "dgrasp.motion.paths:sinusoidal_path",
        "circular": "dgrasp.motion.paths:circular_path",
        "static": "dgrasp.motion.paths:static_path",
    },
    "profile": {  # a belt's speed after the first observation (motion.profiles)
        "constant": "dgrasp.motion.profiles:constant_profile",
        "step": "dgrasp.motion.profiles:step_profile",
        "ramp": "dgrasp.motion.profiles:ramp_profile",
        "stop_and_go": "dgrasp.motion.profiles:stop_and_go_profile",
        "segments": "dgrasp.motion.profiles:segments_profile",
        "random": "dgrasp.motion.profiles:random_profile",
        "modulated": "dgrasp.motion.profiles:modulated_profile",
    },
    "carrier": {  # what moves the object by contact, by path type (sim.carriers)
        "linear": "dgrasp.sim.carriers:LinearBelt",
        "sinusoidal": "dgrasp.sim.carriers:CarrierPlate",
        "circular": "dgrasp.sim.carriers:Turntable",
        "static": "dgrasp.sim.carriers:Pad",
    },
    "object": {  # object.shape (sim.objects)
        "cube": "dgrasp.sim.objects:Cube",
        "cuboid": "dgrasp.sim.objects:Box",
        "cylinder": "dgrasp.sim.objects:Cylinder",
        "mesh": "dgrasp.sim.objects:Mesh",
        "random_urdf": "dgrasp.sim.objects:RandomUrdf",
    },
    "observer": {  # observer.type (trial.observers)
        "ground_truth": "dgrasp.trial.observers:GroundTruthObserver",
        "camera": "dgrasp.trial.observers:CameraObserver",
    },
    "detector": {  # predictor.detector (predict.change)
        "off": "dgrasp.predict.change:no_detector",
        "cusum": "dgrasp.predict.change:cusum_detector",
    },
    "predictor": {  # the path predictor a spec's predictor section builds (predict.configure)
        "rls": "dgrasp.predict.configure:predictor_for",
    },
    "controller": {  # controller.type (controllers)
        "intercept": "dgrasp.controllers.intercept:InterceptController",
        "track": "dgrasp.controllers.track:TrackController",
    },
}
ENTRY_POINTS = {"controller": "dgrasp.controllers"}  # installed packages register names in these groups
IMPORTABLE = frozenset({"controller"})  # kinds a spec may name by "module:attribute"


class UnknownName(LookupError):
    """A name no registry entry, entry point or import path gives (its message names the kind and the choices)."""


def is_import_path(name: str) -> bool:
    """Whether `name` is "module:attribute" rather than a registered name."""
    return ":" in name


def _plugins(kind: str) -> dict[str, Any]:
    group = ENTRY_POINTS.get(kind)
    return {} if group is None else {ep.name: ep for ep in entry_points(group=group)}


def names(kind: str) -> tuple[str, ...]:
    """The names `kind` knows: the built-in ones, then those installed packages register."""
    return (*BUILTIN[kind], *(n for n in sorted(_plugins(kind)) if n not in BUILTIN[kind]))


def knows(kind: str, name: str) -> bool:
    """Whether `name` is one of `kind`'s names (import paths are checked by `load`)."""
    return name in BUILTIN[kind] or name in _plugins(kind)


def check(kind: str, name: str, key: str) -> str:
    """`name` if `kind` gives something by it (an import path is imported to see), else ValueError naming `key`."""
    if not knows(kind, name):
        try:
            load(kind, name)
        except UnknownName as exc:
            raise ValueError(f"{key}: {exc}") from None
    return name


def load(kind: str, name: str) -> Any:
    """The class or function `name` stands for in `kind`, imported now (UnknownName when nothing gives it)."""
    return _load(kind, name)


@cache
def _load(kind: str, name: str) -> Any:
    if name in BUILTIN[kind]:
        return _import(BUILTIN[kind][name], kind, name)
    plugins = _plugins(kind)
    if name in plugins:
        return plugins[name].load()
    if kind in IMPORTABLE and is_import_path(name):
        return _import(name, kind, name)
    allowed = ", ".join(names(kind)) + (' or "module:Class"' if kind in IMPORTABLE else "")
    raise UnknownName(f"unknown {kind} {name!r}; allowed: {allowed}")


def _import(where: str, kind: str, name: str) -> Any:
    module, _, attribute = where.partition(":")
    try:
        found = importlib.import_module(module)
    except Exception as exc:  # a user's module may fail in any way: one line, not a traceback
        raise UnknownName(f"{kind} {name!r}: cannot import {module!r} ({type(exc).__name__}: {exc})") from None
    try:
        return getattr(found, attribute)
    except AttributeError:
        raise UnknownName(f"{kind} {name!r}: module {module!r} has no attribute {attribute!r}") from None
