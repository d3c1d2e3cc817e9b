"""A prediction's velocity and heading, in one place: every controller and planner differentiates a predicted path
`predict(ts) -> (N, 2)` (m, table or robot frame) here, by central differences of DIFF_DT seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

DIFF_DT = 0.01  # s: the step of every central difference of a prediction

Predict = Callable[[np.ndarray], np.ndarray]


def central_difference(predict: Predict, ts) -> np.ndarray:
    """predict(ts + DIFF_DT) − predict(ts − DIFF_DT) (m), (N, 2)."""
    ts = np.asarray(ts, dtype=float)
    return np.asarray(predict(ts + DIFF_DT)) - np.asarray(predict(ts - DIFF_DT))


def velocity(predict: Predict, ts) -> np.ndarray:
    """The predicted velocity at times ts (m/s), (N, 2)."""
    return central_difference(predict, ts) / (2 * DIFF_DT)


def headings(predict: Predict, ts) -> np.ndarray:
    """Direction of the predicted motion at times ts (rad)."""
    d = central_difference(predict, ts)
    return np.arctan2(d[:, 1], d[:, 0])


def speed(predict: Predict, t: float) -> float:
    """The predicted speed at time t (m/s): the chord over t ± DIFF_DT."""
    ts = np.array([t - DIFF_DT, t + DIFF_DT])
    return float(np.linalg.norm(np.diff(predict(ts), axis=0)) / (2 * DIFF_DT))


@dataclass(frozen=True)
class ObjectMotion:
    """The predicted object at time t: (x, y) (m), velocity (m/s), heading (rad) and its rate (rad/s)."""

    xy: np.ndarray
    velocity: np.ndarray
    heading: float
    heading_rate: float


def object_motion(predict: Callable[[np.ndarray], np.ndarray], t: float, headings=None) -> ObjectMotion:
    """The predicted object's state at trial time t (s), from `predict(ts) -> (N, 2)`; the heading and its rate
    from `headings(ts)` when given (a RobotFrame's: the object's own heading, not that of its motion relative to a
    moving base), else from the predicted motion."""
    ts = np.array([t - DIFF_DT, t, t + DIFF_DT])
    p = np.asarray(predict(ts), dtype=float)
    velocity = (p[2] - p[0]) / (2 * DIFF_DT)
    if headings is not None:
        h = np.asarray(headings(ts), dtype=float)
        rate = math.remainder(float(h[2] - h[0]), 2 * math.pi) / (2 * DIFF_DT)
        return ObjectMotion(p[1], velocity, float(h[1]), rate)
    v0, v1 = (p[1] - p[0]) / DIFF_DT, (p[2] - p[1]) / DIFF_DT
    h0, h1 = math.atan2(v0[1], v0[0]), math.atan2(v1[1], v1[0])
    rate = math.remainder(h1 - h0, 2 * math.pi) / DIFF_DT if min(np.hypot(*v0), np.hypot(*v1)) > 1e-6 else 0.0
    heading = math.atan2(velocity[1], velocity[0]) if np.hypot(*velocity) > 1e-6 else 0.0
    return ObjectMotion(p[1], velocity, heading, rate)
