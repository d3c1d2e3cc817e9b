"""After commitment: whether the plan still holds as the prediction moves, and the planner's view from where the arm
is for a re-plan (pure).

A committed grasp waits at one point on the predicted path. The arrival refiner (refine.py) follows small moves of
the prediction: it re-times the close and shifts the gripper by a few millimetres. When the object's motion
changes (a belt that speeds up, slows down or stops), the prediction can move beyond what that fixes: the object
would pass the point before the gripper is down, or its path would pass the point farther off than the fingers
can take. Closing then closes on empty air; instead the controller re-plans: a new candidate from the arm's
present joints, its IK and compute charged like the first plan's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dgrasp.planning.interception import arrival_time, resting

ARRIVAL_WINDOW = 3.0  # s: the arrival is searched this far either side of the planned time (a stop moves it far)
ARRIVAL_DT = 0.005  # s
REPLAN_TPOSE = 0.3  # s: the pre-filter's move time from a hover pose (optimistic; each candidate's IK plan decides)


@dataclass(frozen=True)
class Drift:
    """How the latest prediction sees the committed grasp: the object's predicted arrival at the grasp point (s),
    where the path passes it then (m), and why the plan no longer holds ("" while it does)."""

    t_arrive: float
    crossing: np.ndarray
    broken: str = ""
    sideways: bool = False  # broken because the path passes beside the point (the arrival time still holds)


def lateral_tolerance(spec) -> float:
    """How far (m) the path may pass beside the grasp point and still be caught: half the opening's slack beyond
    the object, less a margin of a quarter of it."""
    return 0.75 * (spec.gripper.max_opening - spec.object.size) / 2


def drift(predict, point, t_planned: float, ready: float, t_gripper: float, tolerance: float, slack: float) -> Drift:
    """Judge a committed grasp at `point` (x, y) planned for `t_planned` (s) with the prediction `predict`: broken
    when the fingers would have to start closing more than `slack` (s) before the gripper is down (`ready`, s) to
    meet the object (unless it rests there until they close), or its path passes more than `tolerance` (m) beside
    the point. (The planner chose the earliest candidate it could reach with its margin to spare, so a small shift
    of the prediction is no reason.)"""
    point = np.asarray(point, dtype=float)
    t_arrive = arrival_time(predict, point, t_planned, ARRIVAL_WINDOW, ARRIVAL_DT)
    crossing = np.asarray(predict(np.array([t_arrive])))[0]
    miss = float(np.linalg.norm(crossing - point))
    if miss > tolerance:
        return Drift(t_arrive, crossing, f"the predicted path passes {miss * 1000:.0f} mm from the grasp point", True)
    waits = resting(predict, (t_arrive + ready + t_gripper) / 2, max(ready + t_gripper - t_arrive, 0.0) / 2)
    if t_arrive - t_gripper < ready - slack and not waits:  # early, and gone again before the fingers close
        early = ready - (t_arrive - t_gripper)
        return Drift(t_arrive, crossing, f"the object would arrive {early:.2f} s before the gripper can close")
    return Drift(t_arrive, crossing)


def from_here(table_at, start_q):
    """The pre-filter's t_pose for a plan made from joints `start_q` (None: the t_pose table's, from the pre-grasp
    pose): from a hover pose the table's move times do not apply, so an optimistic constant lets candidates through
    to their IK plans, which judge them by their real move time."""
    if start_q is None:
        return table_at
    return lambda points, yaws: np.full(len(points), REPLAN_TPOSE)
