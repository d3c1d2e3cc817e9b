"""While the gripper waits at the intercept: re-time the close from every new observation, and shift the gripper
(a short straight move, charged) when the predicted crossing point moves away from it (pure)."""

from __future__ import annotations

import numpy as np

from dgrasp.planning.interception import arrival_time

REFINE_WINDOW = 0.5  # arrival-time refinement searches ± this around the current estimate (s)
MAX_CORRECTIONS = 3  # gripper shifts while waiting for the object
PROVISIONAL_CORRECTIONS = 20  # while the prediction is provisional (an auto ω not yet stable): it is expected to move
CORRECT_TOL = 0.0015  # shift the gripper when the predicted crossing point is this far from it (m)
ARRIVAL_DT = 0.002  # s: the refinement's search step
WIDE_WINDOW = 3.0  # s: the search when the arrival is at the edge of REFINE_WINDOW


class ArrivalRefiner:
    """The arrival time and grasp point while waiting; `refine` returns a correction move (motion, start) or None."""

    def __init__(self, spec, predictor, robot, t_arrive: float, point, grasp):
        self.spec, self.predictor, self.robot, self.grasp = spec, predictor, robot, grasp
        self.t_arrive, self.point = t_arrive, np.asarray(point, dtype=float)
        self.seen = -1
        self.corrections = 0
        self.provisional_shifts = 0  # corrections made on a provisional prediction (not held against the cap)
        self.t_arrival_refined = float("nan")

    def refine(self, t: float, hold_q: np.ndarray, moving: bool, t_gripper: float, provisional: bool = False):
        """After a new observation: the latest predicted arrival; a shift if the crossing point moved, it fits and
        fewer than MAX_CORRECTIONS were made on a settled prediction (PROVISIONAL_CORRECTIONS on a `provisional`
        one, which is expected to move)."""
        if not self.spec.planner.refine_arrival or self.predictor.n == self.seen:
            return None
        self.seen = self.predictor.n
        predict = self.predictor.predict
        self.t_arrive = arrival(predict, self.point, self.t_arrive)
        crossing = np.asarray(predict(np.array([self.t_arrive])))[0]
        cap = PROVISIONAL_CORRECTIONS if provisional else self.provisional_shifts + MAX_CORRECTIONS
        if self.corrections >= cap or np.linalg.norm(crossing - self.point) <= CORRECT_TOL or moving:
            return None
        ledger = self.robot.ledger
        before = ledger.charged_s
        move = self.robot.plan_transfer(hold_q, (*crossing, self.grasp.target[2]), self.grasp.yaw, both_yaws=False)
        start = t + ledger.charged_s - before
        if not (move.ok and start + move.duration < self.t_arrive - t_gripper):
            return None
        self.point, self.corrections = crossing, self.corrections + 1
        self.provisional_shifts += provisional
        self.t_arrive = arrival(predict, self.point, self.t_arrive)
        return move.motion, start


def arrival(predict, point, guess: float) -> float:
    """The predicted arrival at `point` within REFINE_WINDOW of `guess`; if it lies on the window's edge (the
    object's motion changed, say, and the arrival moved by more than the window), searched again within
    WIDE_WINDOW."""
    t = arrival_time(predict, point, guess, REFINE_WINDOW, ARRIVAL_DT)
    if abs(abs(t - guess) - REFINE_WINDOW) < ARRIVAL_DT / 2:
        t = arrival_time(predict, point, guess, WIDE_WINDOW, ARRIVAL_DT)
    return t
