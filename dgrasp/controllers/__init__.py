"""Controllers: state machines that grasp through the environment's steps (pure logic, no simulator).

`base` is what every controller is (phases, the records it reports), `interface` the commands and step results it
exchanges with the environment; `intercept` (the paper's) and `track` are the built-in ones, with their helpers.
`controller.type` names one through dgrasp.registry, or a class by its import path ("mypkg.ctl:MyController").

May import: planning, predict, motion, spec, and dgrasp's shared modules.
"""

from __future__ import annotations

from dgrasp import registry
from dgrasp.controllers.base import Controller
from dgrasp.controllers.intercept import InterceptController
from dgrasp.controllers.track import TrackController

__all__ = ["Controller", "InterceptController", "TrackController", "controller_class", "make_controller"]


def controller_class(name: str) -> type[Controller]:
    """The Controller subclass `name` stands for: a registered name, an entry point's, or "module:Class"."""
    try:
        cls = registry.load("controller", name)
    except registry.UnknownName as exc:
        raise ValueError(f"controller.type: {exc}") from None
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise ValueError(f"controller.type: {name!r} is not a dgrasp.controllers.Controller subclass")
    return cls


def make_controller(spec) -> Controller:
    """The controller the spec's `controller.type` names, built from the spec."""
    return controller_class(spec.controller.type)(spec)
