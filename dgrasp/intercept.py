"""The interception planner (the paper's Algorithm 4), pure numpy: it is given callables, never the simulator.

Times are trial times (s, t = 0 at the first observation); positions are (x, y) in the table frame (m).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np


@dataclass(frozen=True)
class Reach:
    """What an IK solver says about one candidate: feasible, the planned move time (s), why not, and the plan."""

    feasible: bool
    duration: float
    reason: str = ""
    wall_s: float = 0.0
    payload: Any = None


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


@dataclass(frozen=True)
class InterceptPlan:
    """The planner's decision at time `now`: the chosen candidate (None if none), all candidates tried, and cost."""

    now: float
    chosen: Candidate | None
    candidates: tuple[Candidate, ...]
    compute_s: float
    ik_calls: int
    wall_s: float
    reason: str = ""
    payload: Any = None
    predicted: np.ndarray = field(default_factory=lambda: np.empty((0, 2)), repr=False)

    @property
    def ok(self) -> bool:
        return self.chosen is not None


@dataclass(frozen=True)
class ComputeModel:
    """How planning time is charged to the sim clock (s).

    `model`: a fixed `plan_call_s` per pass plus `ik_call_s` per batch of `solvers` IK calls (deterministic).
    `measured`: the wall time of the pass, with each batch of IK calls costing its slowest member (a pool of
    `solvers` solvers working in parallel).
    """

    mode: str
    plan_call_s: float
    ik_call_s: float
    solvers: int

    def expected(self, calls: int) -> float:
        """The modelled charge of a pass with `calls` IK calls (s), used to pre-filter candidates."""
        return self.plan_call_s + self.ik_call_s * -(-calls // self.solvers)

    def charge(self, fit_wall: float, ik_walls: Sequence[float]) -> float:
        batches = [ik_walls[i : i + self.solvers] for i in range(0, len(ik_walls), self.solvers)]
        if self.mode == "model":
            return self.plan_call_s + self.ik_call_s * len(batches)
        return fit_wall + sum(max(b) for b in batches)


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
    compute: ComputeModel
    in_workspace: Callable[[np.ndarray], np.ndarray] = field(default=lambda p: np.ones(len(p), bool))
    bias: float = 0.0  # learnt excess of planned move times over the table (s); grows when candidates arrive late
    object_size: float | None = None  # cube edge (m); with `opening`, enables the approach-corridor check
    opening: float | None = None  # finger opening while waiting (m)
    finger: tuple[float, float] = (0.03, 0.012)  # one finger's footprint from above: along, across the opening (m)

    def plan(self, now: float, predict: Callable[[np.ndarray], np.ndarray], spent: float = 0.0) -> InterceptPlan:
        start = time.perf_counter()
        T = np.arange(0.0, self.horizon + self.dt / 2, self.dt)
        T = T[T > now]
        if len(T) < 2:
            return InterceptPlan(now, None, (), 0.0, 0, 0.0, "horizon reached")
        P = np.asarray(predict(T), dtype=float)
        headings = path_headings(P)
        tp = np.asarray(self.t_pose(P[:, 1]), dtype=float) + self.bias
        left = T - (now + spent + self.compute.expected(self.k) + tp + self.t_gripper)
        usable = np.isfinite(tp) & np.isfinite(P).all(axis=1) & self.in_workspace(P)
        ok = usable & (left > self.margin)
        fit_wall = time.perf_counter() - start
        if not ok.any():
            reason = "no point with time left" if usable.any() else "prediction never within reach"
            charged = self.compute.charge(fit_wall, [])
            return InterceptPlan(now, None, (), charged, 0, time.perf_counter() - start, reason, predicted=P)
        arrive = now + spent + self.compute.expected(self.k) + tp
        picks = self._sample(T, P, headings, ok, arrive)
        if not picks:
            charged = self.compute.charge(fit_wall, [])
            return InterceptPlan(
                now,
                None,
                (),
                charged,
                0,
                time.perf_counter() - start,
                "the object would run into a finger at every point in time",
                predicted=P,
            )
        candidates, walls, payloads = [], [], []
        for i in picks:
            xy = (float(P[i, 0]), float(P[i, 1]))
            answer = self.reach(np.array(xy), float(headings[i]))
            walls.append(answer.wall_s)
            payloads.append(answer.payload)
            candidates.append(
                Candidate(
                    float(T[i]),
                    xy,
                    float(headings[i]),
                    float(tp[i]),
                    float(left[i]),
                    answer.feasible,
                    answer.duration,
                    float("nan"),
                    answer.reason,
                )
            )
        charged = self.compute.charge(fit_wall, walls)
        final, chosen, payload = [], None, None
        for i, c, p in zip(picks, candidates, payloads, strict=True):
            exact_left = c.t - (now + spent + charged + c.t_pose + self.t_gripper) if c.feasible else float("nan")
            if c.feasible and not exact_left > self.margin:
                c = _with(c, feasible=False, time_left=exact_left, reason="arrives too late")
            elif c.feasible and self._blocked(i, T, P, headings, now + spent + charged + c.t_pose):
                c = _with(c, feasible=False, time_left=exact_left, reason="the object would run into a finger")
            else:
                c = _with(c, time_left=exact_left, reason=c.reason or "")
            final.append(c)
            if chosen is None and c.feasible:
                chosen, payload = c, p
        excess = [c.t_pose - c.t_pose_table for c in candidates if c.feasible]
        if chosen is None and excess and max(excess) > 0:
            self.bias += max(excess) + self.dt
        reason = "" if chosen else "no candidate reachable in time"
        return InterceptPlan(
            now, chosen, tuple(final), charged, len(picks), time.perf_counter() - start, reason, payload, P
        )

    def _blocked(self, i: int, T: np.ndarray, P: np.ndarray, headings: np.ndarray, arrive: float) -> bool:
        """Whether the object, on its way to point i, would run into a finger of the open, waiting gripper.

        The fingers wait at the point, across the heading there, from `arrive` (the arm's arrival, s) minus
        FINGER_LEAD; the object is a square of edge `object_size` turning with its heading (cube faces repeat every
        90°). Separating-axis test of the oriented rectangles at every timeline step of that window.
        """
        if self.object_size is None or self.opening is None:
            return False
        window = (T >= arrive - FINGER_LEAD) & (T <= T[i])
        if not window.any():
            return False
        h = headings[i]
        n = np.array([-np.sin(h), np.cos(h)])
        size = np.asarray(self.finger, dtype=float)
        offset = self.opening / 2 - FINGER_INSET + size[1] / 2
        fingers = [(P[i] + side * offset * n, size / 2) for side in (-1.0, 1.0)]
        half = self.object_size / 2 * np.ones(2)
        for centre, extent in fingers:
            if _overlap(P[window], headings[window], half, centre, h, extent).any():
                return True
        return False

    def _sample(self, T, P, headings, ok, arrive) -> list[int]:
        """Indices of up to k usable points: the earliest the object can reach without running into the waiting
        fingers, then every `spacing` metres of path."""
        steps = np.linalg.norm(np.diff(P, axis=0), axis=1)
        along = np.concatenate([[0.0], np.cumsum(steps)])
        picks: list[int] = []
        for i in np.flatnonzero(ok):
            if len(picks) == self.k:
                break
            if picks and along[i] - along[picks[-1]] < self.spacing - 1e-12:
                continue
            if not self._blocked(int(i), T, P, headings, arrive[i] - TABLE_SLACK):
                picks.append(int(i))
        return picks


FINGER_INSET = 0.004  # the fingers' inner faces may be this much inside opening/2 (m)
FINGER_LEAD = 0.15  # the fingers are at the object's height from this long before the arm's arrival (s)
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


def arrival_time(predict: Callable[[np.ndarray], np.ndarray], point, t_guess: float, window: float, dt: float) -> float:
    """When the predicted path passes closest to `point` (m), searched within t_guess ± window (s)."""
    T = np.arange(t_guess - window, t_guess + window + dt / 2, dt)
    P = np.asarray(predict(T))
    d = np.sum((P - np.asarray(point)[None, :]) ** 2, axis=1)
    i = int(np.argmin(d))
    if 0 < i < len(T) - 1:  # parabolic refinement of the squared distance (exact for a straight pass)
        a, b, c = d[i - 1], d[i], d[i + 1]
        den = a - 2 * b + c
        if den > 0:
            return float(T[i] + 0.5 * dt * (a - c) / den)
    return float(T[i])
