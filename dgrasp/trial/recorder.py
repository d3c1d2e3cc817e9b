"""The recorder: the environment's truth and the controller's decisions become one TrialResult (a trials.csv row).

The recorder is the only part of a trial that judges with the simulator's truth: where the object really is at the
planned intercept and when the fingers close, whether the arm touches what it must not, whether the object is
between the fingers and held at lift height. It raises `Stop` to end a trial with a failure reason.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

import numpy as np

from dgrasp.controllers.base import Closed, Committed, Lifted, Phase, Settled
from dgrasp.failures import Failure

TRIALS_SCHEMA = (
    1  # the version of trials.csv's columns (run.json records it): raised when one is dropped, renamed or moved
)
HORIZONS = (0.25, 0.5, 1.0, 2.0, 3.0)  # prediction error is reported this far ahead of the decision (s)
WALL_CLOCK_COLUMNS = ("plan_wall_s", "wall_s", "compute_wall_s")  # trials.csv's columns of wall time (s)
# The failures a trial whose observer never saw the object ends with for want of a prediction: it ends never_seen.
BLIND_FAILURES = (Failure.NOT_CONVERGED.value, Failure.TIMEOUT.value, Failure.NOT_ATTEMPTED.value)
ACCEL_WINDOW_S = 0.05  # measured joint accelerations are averaged over this (s)
NAN = float("nan")


@dataclass(frozen=True)
class TrialResult:
    """One row of trials.csv. Times are sim seconds from the first observation unless named *_wall_s.

    `t_change` is the first change of the path's speed profile (NaN if none), `t_change_detected` the predictor's
    first alarm and `detections` their count, `replans` the plans made after the first commitment;
    `pose_distance` / `pose_angle` the belt pose drawn for the trial by path.pose (m, degrees; NaN otherwise)."""

    trial: int
    seed: int
    path: str
    speed: float
    success: bool = False
    failure_reason: str = ""
    grasp_time: float = NAN
    t_intercept: float = NAN
    intercept_x: float = NAN
    intercept_y: float = NAN
    pred_error: float = NAN
    plan_wall_s: float = 0.0
    observations: int = 0
    t_converged: float = NAN
    plans: int = 0
    ik_candidates: int = 0
    ik_feasible: int = 0
    compute_charged_s: float = 0.0
    ik_solves: int = 0
    compute_wall_s: float = 0.0
    t_pose_planned: float = NAN
    t_arrival_planned: float = NAN
    t_arrival_refined: float = NAN
    close_offset: float = NAN
    lateral_error: float = NAN
    yaw_error: float = NAN  # the gripper yaw off the one the grasp needs at the close (degrees)
    corrections: int = 0
    replans: int = 0
    peak_qd_ratio: float = NAN
    peak_qdd_ratio: float = NAN
    start_offset: float = NAN
    omega: float = NAN
    frames: int = 0
    frames_missed: int = 0
    frames_occluded: int = 0
    frames_out_of_view: int = 0
    frames_missed_watching: int = 0
    obs_error_mean: float = NAN
    sim_s: float = NAN
    wall_s: float = NAN
    pred_err_h025: float = NAN
    pred_err_h050: float = NAN
    pred_err_h100: float = NAN
    pred_err_h200: float = NAN
    pred_err_h300: float = NAN
    t_change: float = NAN
    t_change_detected: float = NAN
    detections: int = 0
    pose_distance: float = NAN
    pose_angle: float = NAN
    detail: str = ""
    example: list | None = field(default=None, compare=False, repr=False)

    @classmethod
    def columns(cls) -> tuple[str, ...]:
        """trials.csv's columns in order (TRIALS_SCHEMA's)."""
        return tuple(f.name for f in fields(cls) if f.name != "example")

    def row(self) -> dict:
        """The trials.csv row (everything but the example trace)."""
        out = asdict(self)
        del out["example"]
        return out


def failed_result(spec, trial: int, reason: Failure, detail: str) -> TrialResult:
    """The row of a trial that produced no result of its own (its worker crashed or timed out)."""
    return TrialResult(trial, spec.seed, spec.path.type, spec.path.speed, failure_reason=reason.value, detail=detail)


class Stop(Exception):
    """Ends a trial with a failure reason."""

    def __init__(self, reason: Failure, detail: str):
        self.reason, self.detail = reason, detail
        super().__init__(f"{reason.value}: {detail}")


class Recorder:
    """Watches one trial: `after_step` after every physics step, `on_decision` for every controller decision."""

    def __init__(self, env, example: bool = False):
        self.env, self.spec, self.world = env, env.spec, env.world
        self.example: list | None = [] if example else None
        self.failure, self.detail = "", ""
        self.success, self.grasp_time = False, NAN
        self.committed = None
        self.predicted_at_intercept = None
        self.actual_at_intercept = None
        self.horizon_errors: dict[str, float] = {}
        self.close_offset = self.lateral_error = self.yaw_error = NAN
        self.missed_watching = 0
        self.t_lifted = NAN
        self.v_limit, self.a_limit = env.robot.datasheet_v, env.robot.datasheet_a
        self.qd_history: list[np.ndarray] = []
        self.peak_qd = self.peak_qdd = 0.0

    # -- after each step --------------------------------------------------------------------------------------

    def after_step(self, step, phase: Phase) -> None:
        """Judge the step just taken, in the phase the controller was in during it."""
        if self.example is not None:
            self.example += [("observation", o.t, o.x, o.y, "") for o in step.observations]
        if step.missed and phase in (Phase.OBSERVING, Phase.THINKING):
            self.missed_watching += step.missed  # the arm is still parked: a miss here is perception's own
        c = self.committed
        if c is not None and self.actual_at_intercept is None and step.t >= c.t:
            self.actual_at_intercept = self.world.object_state().position[:2].copy()
        if phase != Phase.CLOSING:
            self.qd_history.append(self.world.arm.qd())
        else:
            self._joint_peaks()
        if step.t > self.spec.sim.max_sim_s:
            raise Stop(Failure.TIMEOUT, f"sim time budget {self.spec.sim.max_sim_s} s exceeded")
        if phase in (Phase.MOVING, Phase.DESCENDING, Phase.WAITING, Phase.TRACKING):
            self._check_collisions(phase)

    def _joint_peaks(self) -> None:
        """Fold the measured joint velocities since the last fold into the peaks: the velocity, and the
        acceleration over ACCEL_WINDOW_S (a contact impulse or a one-step transient of the joint controllers does not
        dominate it), against the datasheet limits. Not across the CLOSING phase (the fingers squeeze the object on
        its carrier, which then drives the wrist through them): each run of other phases is folded on its own."""
        if not self.qd_history:
            return
        qd = np.array(self.qd_history)
        self.qd_history.clear()
        self.peak_qd = _peak(self.peak_qd, np.abs(qd) / self.v_limit)
        n = max(1, round(ACCEL_WINDOW_S / self.world.dt))
        if len(qd) > n:
            self.peak_qdd = _peak(self.peak_qdd, np.abs(qd[n:] - qd[:-n]) / (n * self.world.dt) / self.a_limit)

    def _check_collisions(self, phase: Phase) -> None:
        w = self.world
        touched = w.arm_contacts()  # one query a step; most steps touch nothing
        if not touched:
            return
        for body, what in ((w.carrier.body, "the carrier"), (w.table, "the table")):
            link = touched.get(body, "")
            if link:
                raise Stop(Failure.COLLISION, f"{link} touched {what} at t = {w.t:.3f} s")
        link = touched.get(w.object, "") if phase in (Phase.MOVING, Phase.DESCENDING, Phase.TRACKING) else ""
        if link:
            raise Stop(Failure.COLLISION, f"{link} hit the object while {phase.value} at t = {w.t:.3f} s")

    # -- decisions --------------------------------------------------------------------------------------------

    def on_decision(self, decision) -> None:
        from dgrasp.sim import moves

        if isinstance(decision, Committed):
            self._committed(decision)
        elif isinstance(decision, Closed):
            self._closed(decision)
        elif isinstance(decision, Settled) and not moves.object_in_hand(self.world, self.spec):
            raise Stop(Failure.MISSED, "the object was not between the fingers when they closed")
        elif isinstance(decision, Lifted):
            self.t_lifted = decision.t

    def _committed(self, decision: Committed) -> None:
        """Prediction error against horizon (vs the carrier's path) at the first commitment and, for an example, the
        decision's geometry; a re-plan's commitment moves the intercept whose prediction error is measured."""
        first = self.committed is None
        self.committed = decision
        offset = self.world.base.offset  # the controller's points are in its base's frame (dgrasp.predict.frame)

        def predict(ts):
            return np.asarray(decision.predict(ts)) + offset(np.asarray(ts, dtype=float))

        self.predicted_at_intercept = predict(np.array([decision.t]))[0]
        self.actual_at_intercept = None
        if first:
            ahead = decision.now + np.array(HORIZONS)
            predicted = predict(ahead)
            truth = self.world.path.position(ahead)
            for h, err in zip(HORIZONS, np.linalg.norm(predicted - truth, axis=1), strict=True):
                self.horizon_errors[f"pred_err_h{round(h * 100):03d}"] = float(err)
        if self.example is None:
            return
        if not first:  # where the object was when the controller re-planned
            x, y = self.world.path.position(decision.now)
            self.example.append(("replan", decision.now, float(x), float(y), True))
        ts = np.arange(decision.now, decision.now + 3.0, 0.02)
        kind = "prediction" if first else "replan_prediction"
        self.example += [(kind, t, x, y, "") for t, (x, y) in zip(ts, predict(ts), strict=True)]
        if first:
            self.example += [
                ("candidate", t, *(np.array([x, y]) + offset(t)).tolist(), ok) for t, x, y, ok in decision.candidates
            ]
        self.example.append(("chosen", decision.t, *(np.asarray(decision.xy) + offset(decision.t)).tolist(), True))

    def _closed(self, decision: Closed) -> None:
        """Where the object is, relative to the grasp point, when the fingers reach its width (m): along the path
        (positive: past the point) and across it."""
        point = np.asarray(decision.point) + self.world.base.offset(self.world.t)  # from the base's frame
        pos = self.world.object_state().position[:2] - point
        along = np.array([np.cos(decision.heading), np.sin(decision.heading)])
        self.close_offset = float(pos @ along)
        self.lateral_error = float(abs(pos[0] * -along[1] + pos[1] * along[0]))
        self.yaw_error = grasp_yaw_error(self.world)
        if self.example is not None:
            obj = self.world.object_state().position
            hand, _ = self.world.arm.ee_pose()
            self.example.append(("object", self.world.t, float(obj[0]), float(obj[1]), ""))
            self.example.append(("gripper", self.world.t, float(hand[0]), float(hand[1]), ""))

    # -- the end ----------------------------------------------------------------------------------------------

    def fail(self, reason: Failure, detail: str) -> None:
        if not self.failure:
            self.failure, self.detail = Failure(reason).value, detail
            self.success = False

    def judge(self, outcome) -> None:
        """The controller finished: a failure it names, or a success claim checked against the truth."""
        from dgrasp.sim import moves

        if outcome.failure is not None:
            self.fail(outcome.failure, outcome.detail)
        elif not moves.held(self.world, self.spec):
            self.fail(Failure.DROPPED, "the object slipped out during the lift")
        elif math.isnan(self.t_lifted):
            self.fail(Failure.ERROR, "the controller claimed success without a lift")
        else:
            self.success, self.grasp_time = True, self.t_lifted

    def result(self, controller, t_end: float, wall: float) -> TrialResult:
        spec, env = self.spec, self.env
        self._joint_peaks()
        seen = env.observer.stats()
        if self.failure in BLIND_FAILURES and seen.frames > 0 and seen.frames_missed == seen.frames:
            why = f"{seen.frames_out_of_view} out of view, {seen.frames_occluded} hidden by another body"
            self.failure = Failure.NEVER_SEEN.value
            self.detail = f"none of the observer's {seen.frames} frames showed the object ({why}); {self.detail}"
        pred_error = NAN
        if self.predicted_at_intercept is not None and self.actual_at_intercept is not None:
            pred_error = float(np.linalg.norm(self.predicted_at_intercept - self.actual_at_intercept))
        ledger = env.ledger
        path = env.world.path
        pose = getattr(path, "pose", None)
        return TrialResult(
            **{
                "trial": env.trial,
                "seed": spec.seed,
                "path": spec.path.type,
                "speed": spec.path.speed,
                "success": bool(self.success),
                "failure_reason": self.failure,
                "grasp_time": float(self.grasp_time),
                "pred_error": pred_error,
                "compute_charged_s": ledger.charged_s,
                "ik_solves": ledger.solves,
                "compute_wall_s": ledger.wall_s,
                "close_offset": float(self.close_offset),
                "peak_qd_ratio": self.peak_qd,
                "peak_qdd_ratio": self.peak_qdd,
                "lateral_error": float(self.lateral_error),
                "yaw_error": float(self.yaw_error),
                "start_offset": env.start_offset,
                "t_change": float(path.profile.first_change),
                "pose_distance": float(pose.distance) if pose is not None else NAN,
                "pose_angle": float(pose.angle) if pose is not None else NAN,
                **asdict(controller.metrics()),
                **asdict(seen),
                "frames_missed_watching": self.missed_watching,
                "sim_s": float(t_end),
                "wall_s": wall,
                "detail": self.detail,
                "example": self.example,
                **self.horizon_errors,
            }
        )


def grasp_yaw_error(world) -> float:
    """How far the gripper's yaw is from the one the object's grasp needs (degrees, modulo the grasp's symmetry:
    a quarter turn for the cube, a half turn otherwise), from the simulator's truth; NaN without a grasp."""
    from dgrasp.controllers.grasp_frame import grasp_yaw
    from dgrasp.planning.grasp import Grasp

    grasp = world.grasp
    if not isinstance(grasp, Grasp):
        return NAN
    period = math.pi / 2 if grasp.symmetric else math.pi
    _, quat = world.arm.ee_pose()
    needed = world.object_state().yaw + grasp.yaw_offset
    return abs(math.degrees(math.remainder(grasp_yaw(quat) - needed, period)))


def _peak(peak: float, ratios: np.ndarray) -> float:
    """The larger of `peak` and the largest row maximum of `ratios` (steps × joints); a row with a NaN is
    skipped whole, as a step with a non-finite joint velocity is."""
    rows = ratios.max(axis=1)
    rows = rows[~np.isnan(rows)]
    return max(peak, float(rows.max())) if rows.size else peak
