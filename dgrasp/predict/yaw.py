"""The object's yaw, predicted from the path (pure numpy).

An object rides its carrier: a belt keeps its yaw, the turntable and the carrier plate turn it with the path's
heading. So the grasp yaw it needs at a time t is the predicted heading there plus a constant offset, which the
observed yaws measure: offset = circular mean over the last `window` observations of
(observed yaw + grasp offset − predicted heading at the observation), modulo `period` (π: a parallel gripper
closes the same either way round).

    yaw_grasp(t) = heading_pred(t) + offset
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable

import numpy as np

from dgrasp.predict.derivatives import headings


class YawOffset:
    """The grasp yaw's offset from the predicted heading (rad), from observed object yaws.

    Parameters
    ----------
    grasp_offset : grasp yaw minus object yaw of the chosen grasp (rad, dgrasp/grasp.py).
    period : the grasp's symmetry (rad).
    window : observations the mean runs over.
    """

    def __init__(self, grasp_offset: float, period: float = math.pi, window: int = 15):
        if not period > 0:
            raise ValueError(f"period must be > 0, got {period}")
        if window < 1:
            raise ValueError(f"window must be >= 1, got {window}")
        self.grasp_offset, self.period = float(grasp_offset), float(period)
        self.samples: deque[tuple[float, float]] = deque(maxlen=window)

    def reset(self) -> None:
        self.samples.clear()

    def update(self, t: float, yaw: float) -> None:
        """Record the object's observed yaw (rad) at time t (s); a non-finite yaw (not seen) is skipped."""
        if math.isfinite(yaw):
            self.samples.append((float(t), float(yaw)))

    def estimate(self, predict: Callable[[np.ndarray], np.ndarray]) -> float:
        """The offset (rad, within ± period/2) under the prediction `predict(ts) -> (N, 2)`; 0 without yaws."""
        if not self.samples:
            return 0.0
        t, yaw = np.array(self.samples).T
        d = yaw + self.grasp_offset - headings(predict, t)
        k = 2 * np.pi / self.period  # mean of angles on a circle of circumference `period`
        return float(math.atan2(np.mean(np.sin(k * d)), np.mean(np.cos(k * d))) / k)
