"""The interception planner (the paper's Algorithm 4), pure numpy: it is given callables, never the simulator.

Times are trial times (s, t = 0 at the first observation); positions are (x, y) in the table frame (m).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from dgrasp.planning.compute import ComputeLedger


@dataclass(frozen=True)
class Reach:
    """What an IK solver says about one candidate: feasible, the planned move time (s), why not, and the plan."""

    feasible: bool
    duration: float
    reason: str = ""
    wall_s: float = 0.0
    payload: Any = None
    cost_s: float = 0.0  # sim time charged for this candidate's IK (s)
    solves: int = 0  # IK solves made for it


class ReachSolver(Protocol):
    def __call__(self, xy: np.ndarray, yaw: float) -> Reach: ...


@dataclass(frozen=True)
class Candidate:
    t: float
    xy: tuple[float, float]
    yaw: float
    t_pose_table: float
    time_left_table: float
    feasible: bool = False
    t_pose: float = float("nan")
    time_left: float = float("nan")
    reason: str = "not tried"
    heading: float = float("nan")  # the object's predicted heading there (rad): early or late is measured along it


@dataclass(frozen=True)
class InterceptPlan:
    """The planner's decision at time `now`: the chosen candidate (None if none), all candidates tried, and cost.

    `compute_s` is the sim time charged for the whole pass (fit, timeline and every IK solve); `solves` counts the
    solves; `reason` says why nothing was chosen (it starts with "ik_timeout" when the IK budget was the cause).
    """

    now: float
    chosen: Candidate | None
    candidates: tuple[Candidate, ...]
    compute_s: float
    solves: int
    wall_s: float
    reason: str = ""
    payload: Any = None
    predicted: np.ndarray = field(default_factory=lambda: np.empty((0, 2)), repr=False)

    @property
    def ok(self) -> bool:
        return self.chosen is not None


def path_headings(points: np.ndarray) -> np.ndarray:
    """Direction of motion along a sampled path (rad), by central differences."""
    d = np.gradient(points, axis=0)
    return np.arctan2(d[:, 1], d[:, 0])


@dataclass
class InterceptPlanner:
    """Choose where and when to meet the object.

    timeline T = {0, dt, …, horizon}; predicted positions on T; time left per point
    = t − (now + compute spent + t_pose(y) + t_gripper); k candidates from the first point with time left > 0,
    spaced `spacing` metres apart along the prediction; IK for each; the earliest feasible candidate whose time
    left — recomputed with the move time planned from its IK answer and the compute just charged — exceeds
    `margin` is chosen.
    """

    t_pose: Callable[[np.ndarray], np.ndarray]
    t_gripper: float
    horizon: float
    dt: float
    k: int
    spacing: float
    margin: float
    reach: ReachSolver
    compute: ComputeLedger
    in_workspace: Callable[[np.ndarray, np.ndarray], np.ndarray] = field(default=lambda p, t: np.ones(len(p), bool))
    bias: float = 0.0  # learnt excess of planned move times over the table (s); grows when candidates arrive late
    object_half: tuple[float, float] | None = None  # footprint half-extents along the grasp frame's x and y (m); with
    # `opening`, enables the approach-corridor check
    yaw_offset: float = 0.0  # grasp yaw minus the predicted heading (rad): 0 for the cube; set before each pass
    opening: float | None = None  # finger opening while waiting (m)
    finger: tuple[float, float] = (0.03, 0.012)  # one finger's footprint from above: along, across the opening (m)
    t_pose_xy: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None  # t_pose(points, yaws); else t_pose(y)
    headings: Callable[[np.ndarray], np.ndarray] | None = None  # the object's heading at times T; else from P
    yaw_period: float | None = None  # the grasp's yaw symmetry (rad; π/2 for the cube): each candidate then takes
    # the equivalent grasp yaw nearest `reference_yaw` (the pre-grasp's), the least wrist turn
    reference_yaw: float = -np.pi / 2

    def plan(self, now: float, predict: Callable[[np.ndarray], np.ndarray], spent: float = 0.0) -> InterceptPlan:
        """Plan at trial time `now` (s) from the prediction `predict(T) -> (N, 2)`; `spent` is compute already
        charged since `now` (s). Every charge goes to `compute` (the trial's ledger)."""
        start, mark = time.perf_counter(), self.compute.charged_s
        T = np.arange(0.0, self.horizon + self.dt / 2, self.dt)
        T = T[T > now]
        if len(T) < 2:
            self.compute.charge_pass(time.perf_counter() - start)
            return self._none(now, start, mark, "horizon reached")
        P = np.asarray(predict(T), dtype=float)
        headings = path_headings(P) if self.headings is None else np.asarray(self.headings(T), dtype=float)
        yaws = self._grasp_yaws(headings)
        table = self.t_pose_xy(P, yaws) if self.t_pose_xy is not None else self.t_pose(P[:, 1])
        tp = np.asarray(table, dtype=float) + self.bias
        arrive = now + spent + self.compute.model.expected(self.k) + tp
        usable = np.isfinite(tp) & np.isfinite(P).all(axis=1) & self.in_workspace(P, T)
        ok = usable & (T - (arrive + self.t_gripper) > self.margin)
        picks = self._sample(T, P, yaws, ok, arrive) if ok.any() else []
        self.compute.charge_pass(time.perf_counter() - start)
        if not ok.any():
            reason = "no point with time left" if usable.any() else "prediction never within reach"
            return self._none(now, start, mark, reason, P)
        if not picks:
            return self._none(now, start, mark, "the object would run into a finger at every point in time", P)
        tried = [self._try(i, T, P, yaws, tp, arrive, float(headings[i])) for i in picks]
        charged = self.compute.charged_s - mark
        final, chosen, payload = [], None, None
        for i, (c, answer) in zip(picks, tried, strict=True):
            c = self._judge(c, i, T, P, yaws, now + spent + charged)
            final.append(c)
            if chosen is None and c.feasible:
                chosen, payload = c, answer.payload
        excess = [c.t_pose - c.t_pose_table for c, _ in tried if c.feasible]
        if chosen is None and excess and max(excess) > 0:
            self.bias += max(excess) + self.dt
        solves = sum(answer.solves for _, answer in tried)
        reason = "" if chosen else _no_choice_reason(final)
        wall = time.perf_counter() - start
        return InterceptPlan(now, chosen, tuple(final), charged, solves, wall, reason, payload, P)

    def _none(self, now, start, mark, reason, P=None) -> InterceptPlan:
        predicted = np.empty((0, 2)) if P is None else P
        charged = self.compute.charged_s - mark
        return InterceptPlan(now, None, (), charged, 0, time.perf_counter() - start, reason, predicted=predicted)

    def _grasp_yaws(self, headings: np.ndarray) -> np.ndarray:
        """The grasp yaw at each timeline point (rad): heading + yaw_offset, or with `yaw_period` its equivalent
        nearest `reference_yaw`."""
        yaws = headings + self.yaw_offset
        if self.yaw_period is None:
            return yaws
        p, ref = self.yaw_period, self.reference_yaw
        return ref + np.mod(yaws - ref + p / 2, p) - p / 2

    def _try(self, i: int, T, P, yaws, tp, arrive, heading: float) -> tuple[Candidate, Reach]:
        """Solve IK for timeline point i: the candidate as the reach solver sees it, and its answer."""
        xy = (float(P[i, 0]), float(P[i, 1]))
        yaw = float(yaws[i])
        answer = self.reach(np.array(xy), yaw)
        left = float(T[i] - (arrive[i] + self.t_gripper))
        c = Candidate(float(T[i]), xy, yaw, float(tp[i]), left, answer.feasible, answer.duration, heading=heading)
        return _with(c, reason=answer.reason), answer

    def _judge(self, c: Candidate, i: int, T, P, yaws, ready: float) -> Candidate:
        """A feasible candidate's time left with its planned move time, the arm ready to move at `ready` (s)."""
        if not c.feasible:
            return c
        exact_left = c.t - (ready + c.t_pose + self.t_gripper)
        if not exact_left > self.margin:
            return _with(c, feasible=False, time_left=exact_left, reason="arrives too late")
        if self._blocked(i, T, P, yaws, ready + c.t_pose):
            return _with(c, feasible=False, time_left=exact_left, reason="the object would run into a finger")
        return _with(c, time_left=exact_left, reason="")

    def _blocked(self, i: int, T: np.ndarray, P: np.ndarray, yaws: np.ndarray, arrive: float) -> bool:
        """Whether the object, on its way to point i, would run into a finger of the open, waiting gripper.

        The fingers wait at the point, at the grasp yaw there (`yaws`, _grasp_yaws), from `arrive` (the arm's
        arrival, s) minus FINGER_LEAD; the object is a rectangle of half-extents `object_half` turning with its
        heading (the cube's faces repeat every 90°). Separating-axis test of the oriented rectangles at every
        timeline step of that window.
        """
        if self.object_half is None or self.opening is None:
            return False
        window = (T >= arrive - FINGER_LEAD) & (T <= T[i])
        if not window.any():
            return False
        h = yaws[i]
        n = np.array([-np.sin(h), np.cos(h)])
        size = np.asarray(self.finger, dtype=float)
        offset = self.opening / 2 - FINGER_INSET + size[1] / 2
        fingers = [(P[i] + side * offset * n, size / 2) for side in (-1.0, 1.0)]
        half = np.asarray(self.object_half, dtype=float)
        for centre, extent in fingers:
            if _overlap(P[window], yaws[window], half, centre, h, extent).any():
                return True
        return False

    def _sample(self, T, P, yaws, ok, arrive) -> list[int]:
        """Indices of up to k usable points: the earliest the object can reach without running into the waiting
        fingers, then every `spacing` metres of path (of time at REST_SPACING for an object at rest). With
        `yaw_period`, a point whose grasp yaw the object would run into takes the other equivalent yaw (a quarter
        turn for the cube) if that one is clear: `yaws` is updated in place."""
        steps = np.linalg.norm(np.diff(P, axis=0), axis=1)
        # where the object rests (relative to the robot), candidates are spaced in time as if it moved at REST_SPACING
        steps = np.where(steps < RESTING * np.diff(T), REST_SPACING * np.diff(T), steps)
        along = np.concatenate([[0.0], np.cumsum(steps)])
        picks: list[int] = []
        for i in np.flatnonzero(ok):
            if len(picks) == self.k:
                break
            if picks and along[i] - along[picks[-1]] < self.spacing - 1e-12:
                continue
            first = float(yaws[i])
            for yaw in self._equivalents(first):
                yaws[i] = yaw
                if not self._blocked(int(i), T, P, yaws, arrive[i] - TABLE_SLACK):
                    picks.append(int(i))
                    break
            else:
                yaws[i] = first
        return picks

    def _equivalents(self, yaw: float) -> tuple[float, ...]:
        """The distinct grasp yaws to try at a point, the nearest the reference first (a parallel gripper's yaw and
        the yaw half a turn away are one grasp, and IK tries both)."""
        if self.yaw_period is None or self.yaw_period >= np.pi:
            return (yaw,)
        return tuple(yaw + k * self.yaw_period for k in range(round(np.pi / self.yaw_period)))


FINGER_INSET = 0.004  # the fingers' inner faces may be this much inside opening/2 (m)
FINGER_LEAD = 0.15  # the fingers are at the object's height from this long before the arm's arrival (s)
ARRIVE_TOL = 0.001  # m: an object this close to its nearest approach for longer than REST_DWELL (s) rests there
REST_DWELL = 0.25
RESTING = 0.005  # m/s: a predicted path slower than this over an arrival window is an object at rest
REST_SPACING = 0.1  # m/s: an object at rest gets candidates spaced in time as a belt at this speed would
TABLE_SLACK = 0.3  # the pre-filter by table times assumes the arm may arrive this much earlier (s)


def _overlap(centres: np.ndarray, angles: np.ndarray, half: np.ndarray, centre, angle: float, extent) -> np.ndarray:
    """Whether squares at `centres` turned by `angles` (half-extents `half`) overlap the rectangle at `centre`
    turned by `angle` (half-extents `extent`); separating-axis test, vectorised over the squares."""
    a = np.stack([np.stack([np.cos(angles), np.sin(angles)], -1), np.stack([-np.sin(angles), np.cos(angles)], -1)], 1)
    b = np.array([[np.cos(angle), np.sin(angle)], [-np.sin(angle), np.cos(angle)]])
    d = np.asarray(centre)[None, :] - centres
    separated = np.zeros(len(centres), bool)
    for k in range(2):
        for axis in (a[:, k, :], np.broadcast_to(b[k], a[:, k, :].shape)):
            ra = np.abs(np.einsum("nj,nij->ni", axis, a)) @ half
            rb = np.abs(axis @ b.T) @ np.asarray(extent)
            separated |= np.abs(np.einsum("nj,nj->n", d, axis)) > ra + rb
    return ~separated


def _with(c: Candidate, **changes) -> Candidate:
    return Candidate(**{**c.__dict__, **changes})


def _no_choice_reason(candidates: Sequence[Candidate]) -> str:
    """Why a pass chose nothing: "ik_timeout" when every candidate that failed IK ran out of its budget."""
    unsolved = [c for c in candidates if c.reason not in ("arrives too late", "the object would run into a finger")]
    if unsolved and all(c.reason.startswith("ik_timeout") for c in unsolved):
        return "ik_timeout: every candidate ran out of its IK time budget (planner.ik_timeout)"
    return "no candidate reachable in time"


def _resting(P: np.ndarray, T: np.ndarray) -> bool:
    """Whether the path sampled at P (N, 2) over times T is slower than RESTING on average (its length, not the
    distance of its ends: a circle returns to where it started)."""
    length = float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())
    return length < RESTING * float(T[-1] - T[0])


def resting(predict: Callable[[np.ndarray], np.ndarray], t: float, window: float) -> bool:
    """Whether the predicted object stays at rest (relative to the robot) over t ± window (s)."""
    T = np.linspace(t - window, t + window, 25)
    return _resting(np.asarray(predict(T)), T)


def arrival_time(predict: Callable[[np.ndarray], np.ndarray], point, t_guess: float, window: float, dt: float) -> float:
    """When the predicted path passes closest to `point` (m), searched within t_guess ± window (s)."""
    T = np.arange(t_guess - window, t_guess + window + dt / 2, dt)
    P = np.asarray(predict(T))
    if _resting(P, T):
        return float(t_guess)  # an object at rest (relative to the robot) arrives whenever the gripper is there
    d = np.sum((P - np.asarray(point)[None, :]) ** 2, axis=1)
    i = int(np.argmin(d))
    near = np.flatnonzero(d <= d[i] + ARRIVE_TOL**2)
    if len(near) * dt > REST_DWELL:  # it comes to rest there (the base stops): it has arrived when it gets there
        return float(T[near[0]])
    if 0 < i < len(T) - 1:  # parabolic refinement of the squared distance (exact for a straight pass)
        a, b, c = d[i - 1], d[i], d[i + 1]
        den = a - 2 * b + c
        if den > 0:
            return float(T[i] + 0.5 * dt * (a - c) / den)
    return float(T[i])
