"""Controllers: state machines that grasp through the environment (pure logic). `controller.type` picks one here.

A new controller is one file (a `Controller` subclass) and one line in CONTROLLERS.
"""

from __future__ import annotations

from dgrasp.controllers.base import Controller
from dgrasp.controllers.intercept import InterceptController
from dgrasp.controllers.track import TrackController

CONTROLLERS: dict[str, type[Controller]] = {"intercept": InterceptController, "track": TrackController}


def make_controller(spec) -> Controller:
    """The controller the spec's `controller.type` names."""
    try:
        cls = CONTROLLERS[spec.controller.type]
    except KeyError:
        raise ValueError(f"controller.type: unknown controller {spec.controller.type!r}") from None
    return cls(spec)
