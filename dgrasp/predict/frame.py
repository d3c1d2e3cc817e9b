"""The robot's frame: a path predictor read from a base that may drive (pure numpy).

The predictor fits what the robot observes, the object's path in the table frame. A controller plans in the frame of
its own base, translated to the base's home position: the frame its IK, its t_pose table and its joint commands
live in. `RobotFrame` offsets every prediction by the base's own motion (its odometry, dgrasp.motion.odometry), so
a point predicted for time t is where the object will be relative to where the base will be at t. With a base that never
moves the offset is exactly zero and predictions are the predictor's own, bit for bit.

Headings: an object's heading is its direction of motion in the table frame, not relative to the moving base. When
the base moves, or the object rests (a static path), `headings(ts)` gives it from the table-frame prediction, and
where the predicted speed is below SLOW from the object's latest observed yaw (the direction of a resting object's
motion is noise). Otherwise `headings` is None and planners take headings from the predicted points, as always.
"""

from __future__ import annotations

import math

import numpy as np

from dgrasp.motion.odometry import STILL, BaseMotion
from dgrasp.predict import derivatives
from dgrasp.predict.derivatives import ObjectMotion, velocity

SLOW = 0.01  # m/s: below this predicted speed an object's heading is its observed yaw


class RobotFrame:
    """`predictor` (a PathPredictor) read in the frame of a base moving by `base`; every other attribute is the
    predictor's. `own_headings`: headings from the table-frame motion and observed yaw (see the module)."""

    def __init__(self, predictor, base: BaseMotion = STILL, own_headings: bool = False):
        still = not base.moves and base.start == (0.0, 0.0)  # then predictions are the predictor's own
        self.__dict__.update(inner=predictor, base=base, own_headings=own_headings, yaw=math.nan, still=still)

    def __getattr__(self, name: str):
        return getattr(self.inner, name)

    def __setattr__(self, name: str, value) -> None:
        setattr(self.inner, name, value)

    def observe(self, obs) -> None:
        """Absorb one observation (table frame: t (s), x, y (m), yaw (rad))."""
        self.inner.update(obs.t, obs.x, obs.y)
        if math.isfinite(getattr(obs, "yaw", math.nan)):
            self.__dict__["yaw"] = float(obs.yaw)

    def predict(self, ts) -> np.ndarray:
        """The object's predicted position relative to the base's home-translated frame at times ts (m), (N, 2)."""
        P = self.inner.predict(ts)
        if self.still:
            return P
        return P - self.base.offset(np.asarray(ts, dtype=float))

    def to_world(self, points, ts) -> np.ndarray:
        """Points of this frame at times ts back in the table frame (m)."""
        return np.asarray(points, dtype=float) + self.base.offset(np.asarray(ts, dtype=float))

    # -- the prediction's motion: every controller asks here (dgrasp.predict.derivatives computes it) -----------

    def motion(self, t: float, own_heading: bool = True) -> ObjectMotion:
        """The predicted object at trial time t (s): position (m) and velocity (m/s) in this frame, heading (rad) and
        its rate; the heading the object's own (`headings`, where it has one) unless `own_heading` is False, then
        that of its predicted motion in this frame."""
        return derivatives.object_motion(self.predict, t, self.headings if own_heading else None)

    def speed(self, t: float) -> float:
        """The predicted speed at trial time t in this frame (m/s)."""
        return derivatives.speed(self.predict, t)

    def motion_headings(self, ts) -> np.ndarray:
        """Direction of the predicted motion in this frame at times ts (rad)."""
        return derivatives.headings(self.predict, ts)

    @property
    def headings(self):
        """A function ts -> the object's heading at ts (rad, table frame), or None (see the module)."""
        return self._headings if self.own_headings else None

    def _headings(self, ts) -> np.ndarray:
        v = velocity(self.inner.predict, ts)
        out = np.arctan2(v[..., 1], v[..., 0])
        if math.isfinite(self.yaw):
            out = np.where(np.hypot(v[..., 0], v[..., 1]) < SLOW, self.yaw, out)
        return out


def in_robot_frame(predictor, spec) -> RobotFrame:
    """The controller's view of `predictor` for the spec's base (dgrasp.motion.odometry.base_motion)."""
    from dgrasp.motion.odometry import base_motion

    base = base_motion(spec)
    return RobotFrame(predictor, base, base.moves or spec.path.type == "static")
