"""When a waiting gripper closes on an object that moves between its fingers (pure numpy).

The hand waits at the grasp point; the object passes along the grasp frame's x axis, across the closing line. Its
material sweeps past the finger pads: the grasp's `sweep` (dgrasp.planning.grasp.sweep_reach) gives, for each position s
along the motion (object frame, m), half the span of that material along the closing line (the pad that touches
first pushes material off the line across to the other, so the pads hold it at a gap of its span). The fingers
close at a constant rate and hold the object where they close on that span ("touch" below). `close_schedule` picks
the start whose first touch is nearest the grasp point's arrival: at the arrival itself when the closing fingers clear
everything that passes before it (a box, a cylinder, the duck: then it is the width's t_gripper; a T whose bar
leads: the bar's grip), otherwise just before or after it, on the material there (a T whose crossbar leads: its
trailing edge). Timed by the width alone, the pads of a waisted object reach it only after it has gone on; timed by
the grip alone, they meet a wider leading part too soon and push it.

Frames: object frame (dgrasp/grasp.py); the closing direction `angle`, the motion axis angle + π/2. Times are
before the arrival (τ > 0) or after it (τ < 0), in s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

START_STEP = 0.001  # s between the starts tried
MIN_SPEED = 1e-3  # m/s: an object slower than this does not pass the fingers
YAW_MARGIN = math.radians(3.0)  # rad: the grasp-yaw error a close on a turning cube is kept clear of
TURNING = 0.1  # rad/s: a heading that turns faster than this turns the object under the closing fingers


@dataclass(frozen=True)
class CloseSchedule:
    """Start closing `lead` s before the grasp point's arrival; the pads touch `duration` s after the start."""

    lead: float
    duration: float

    @property
    def contact(self) -> float:
        """When the pads touch, relative to the arrival (s, < 0 before it)."""
        return self.duration - self.lead


def turning_lag(width: float, velocity: float, yaw_rate: float) -> float:
    """How long after the arrival (s) fingers closing at `velocity` (m/s, both together) should reach the width
    (m) of a square footprint that turns at `yaw_rate` (rad/s) under them: 0 unless it turns.

    Its extent across the closing line, width · (|cos Δθ| + |sin Δθ|), grows at up to width · |yaw_rate| away from
    alignment: for a 5 cm cube on the turntable at 0.3 m/s (2 rad/s) as fast as the fingers close (0.1 m/s). Reaching
    the width at the arrival, a grasp yaw a few degrees off has them touch a corner before alignment, and the cube
    is held askew (every drop of the intercept controller there: 21° off). Reaching it width · YAW_MARGIN / velocity
    later keeps them clear of the cube until alignment for yaw errors up to YAW_MARGIN; they touch just after it.
    """
    return width * YAW_MARGIN / velocity if abs(yaw_rate) > TURNING else 0.0


def centre_need(sweep) -> float:
    """The pads' gap (m) at which they close on the material at the grasp point (s = 0): the span of the sweep's
    sample there; 0 without a sweep. A waiting hand keeps time for this close as well as for the grip's, which can
    be shorter."""
    if not sweep:
        return 0.0
    s, reach = np.array(sweep, dtype=float).T
    return float(2 * reach[int(np.argmin(np.abs(s)))])


def close_schedule(sweep, speed: float, leading: int, opening: float, velocity: float) -> CloseSchedule | None:
    """The close of fingers open `opening` (m), closing at `velocity` (m/s, both together), whose first touch of
    the object passing at `speed` (m/s) is nearest its arrival, with its +s side leading (`leading` +1), its −s side
    (−1) or either (0: the worse of the two). Every start that touches some material first is tried, START_STEP
    apart; None when none touches material (or the object does not pass: speed below MIN_SPEED)."""
    if speed < MIN_SPEED:
        return None
    s, reach = np.array(sweep, dtype=float).T
    if leading == 0:
        reach = np.maximum(reach, reach[::-1])  # the grid is symmetric about 0
    elif leading < 0:
        s = -s
    tau, need = s / speed, 2 * reach  # each sample is between the pads from τ − half to τ + half (s before arrival)
    half = abs(s[1] - s[0]) / speed / 2 if len(s) > 1 else 0.0
    solid = need > 0
    if not solid.any():
        return None
    centre = int(np.argmin(np.abs(tau)))
    first = tau[centre] + (opening - need[centre]) / velocity
    # a start earlier than the latest bound touches the leading material as it enters, as that one does; one later
    # than the earliest touches nothing
    reach_at = tau[solid] + (opening - need[solid]) / velocity
    lo = math.floor((reach_at.min() - half - first) / START_STEP)
    hi = math.ceil((reach_at.max() + half - first) / START_STEP)
    starts = first + np.arange(lo, hi + 1) * START_STEP  # offset 0 (`first`) exactly among them
    touches = first_touches(tau, need, half, starts, opening, velocity)
    if not np.isfinite(touches).any():
        return None
    best = int(np.nanargmin(np.where(np.isfinite(touches), np.abs(touches), np.nan)))
    return CloseSchedule(float(starts[best]), float(starts[best] - touches[best]))


def first_touches(tau, need, half: float, starts, opening: float, velocity: float) -> np.ndarray:
    """For each start (s before the arrival), when the closing pads first touch material (s before the arrival;
    −inf when they never do). The pads are `need` apart (m) at τ* = start − (opening − need) / velocity; a sample
    between them from τ − half to τ + half is touched at min(τ*, τ + half) if τ* ≥ τ − half."""
    reached = starts[:, None] - (opening - need[None, :]) / velocity  # τ* per start and sample
    touched = (reached >= tau - half) & (need > 0) & (tau - half <= starts[:, None])
    when = np.where(touched, np.minimum(reached, tau + half), -np.inf)
    return when.max(axis=1)
