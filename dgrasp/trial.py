"""One dynamic-grasp trial, end to end: the one place that wires world, arm, observer, predictor and planner.

Timeline (trial time t, s): the carrier ramps up before t = 0; the observer samples from t = 0; once the predictor
has converged the planner chooses an intercept (its compute time is charged to the sim clock: the world keeps
moving while the robot thinks); the arm moves above the intercept, descends, waits, starts closing t_gripper
before the object's predicted arrival, then lifts. Grasp time is the sim time from the first observation to the
object held at lift height.
"""

from __future__ import annotations

import functools
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from dgrasp.compute import ComputeLedger
from dgrasp.failures import Failure
from dgrasp.intercept import InterceptPlan, arrival_time
from dgrasp.observe import make_observer
from dgrasp.predict.setup import predictor_for
from dgrasp.spec import ExperimentSpec
from dgrasp.timing import gripper_close_time

LIFT_HOLD = 0.3  # hold after the lift before judging (s)
CLOSE_SETTLE = 0.1  # extra time after t_gripper for the fingers to squeeze (s)
REFINE_WINDOW = 0.5  # arrival-time refinement searches ± this around the current estimate (s)
MAX_CORRECTIONS = 3  # gripper shifts while waiting for the object
CORRECT_TOL = 0.0015  # shift the gripper when the predicted crossing point is this far from it (m)
HORIZONS = (0.25, 0.5, 1.0, 2.0, 3.0)  # prediction error is reported this far ahead of the decision (s)


@dataclass(frozen=True)
class TrialResult:
    """One row of trials.csv. Times are sim seconds from the first observation unless named *_wall_s."""

    trial: int
    seed: int
    path: str
    speed: float
    success: bool
    failure_reason: str
    grasp_time: float
    t_intercept: float
    intercept_x: float
    intercept_y: float
    pred_error: float
    plan_wall_s: float
    observations: int
    t_converged: float
    plans: int
    ik_candidates: int
    ik_feasible: int
    compute_charged_s: float
    ik_solves: int
    compute_wall_s: float
    t_pose_planned: float
    t_arrival_planned: float
    t_arrival_refined: float
    close_offset: float
    lateral_error: float
    corrections: int
    start_offset: float
    omega: float
    frames: int
    frames_missed: int
    frames_occluded: int
    frames_out_of_view: int
    frames_missed_watching: int
    obs_error_mean: float
    sim_s: float
    wall_s: float
    pred_err_h025: float = float("nan")
    pred_err_h050: float = float("nan")
    pred_err_h100: float = float("nan")
    pred_err_h200: float = float("nan")
    pred_err_h300: float = float("nan")
    detail: str = ""
    example: list | None = field(default=None, compare=False, repr=False)

    def row(self) -> dict:
        """The trials.csv row (everything but the example trace)."""
        out = asdict(self)
        del out["example"]
        return out


WALL_CLOCK_COLUMNS = ("plan_wall_s", "wall_s", "compute_wall_s")


@dataclass(frozen=True)
class TrialView:
    """What a recorder may see after each step: the phase (ramp, observing, thinking, moving, descending, waiting,
    closing, lifting), and once decided, the chosen intercept (x, y) and the predicted path at the decision (N, 2)."""

    phase: str
    intercept: tuple[float, float] | None = None
    predicted: np.ndarray | None = None


def trial_rng(spec: ExperimentSpec, trial: int) -> np.random.Generator:
    """The one random generator of trial `trial`: seeded from SeedSequence([seed, trial])."""
    return np.random.default_rng(np.random.SeedSequence([spec.seed, trial]))


def run_trial(spec: ExperimentSpec, trial: int, recorder=None, example: bool = False) -> TrialResult:
    """Run trial `trial` of `spec` from scratch. A failure is a result with a reason, never an exception.

    `recorder`, if given, is called as recorder(world, view) after every physics step with a TrialView (phase,
    decision); it is for rendering and must not change the world. With `example`, the result carries the trial's
    geometry for the top-down plot (rows of kind truth, observation, prediction, candidate, chosen, object,
    gripper).
    """
    from dgrasp.sim.world import WorldError

    wall0 = time.perf_counter()
    rng = trial_rng(spec, trial)
    offset = float(rng.uniform(-spec.evaluate.start_jitter, spec.evaluate.start_jitter))
    run = _Trial(spec, trial, rng, offset, recorder, example)
    try:
        run.go()
    except WorldError as exc:
        if exc.reason == "diverged":
            run.fail(Failure.DIVERGED, exc.detail)
        elif run.plan is None:
            run.fail(run.no_plan_reason(), f"the object left the table before an intercept was found ({exc.detail})")
        elif run.phase == "lifting":
            run.fail(Failure.DROPPED, f"the object left the table during the lift ({exc.detail})")
        else:
            run.fail(Failure.MISSED, f"the object left the table ({exc.detail})")
    finally:
        run.close()
    return run.result(time.perf_counter() - wall0)


@functools.lru_cache(maxsize=8)
def _resources(spec_json: str):
    """Per-process, per-setting resources: the t_pose table, the IK solver pool and the pre-grasp joints."""
    from dgrasp.sim.trial_support import TrialResources
    from dgrasp.sweep import tpose_table

    spec = ExperimentSpec.model_validate_json(spec_json)
    return TrialResources(spec, tpose_table(spec))


def resources(spec: ExperimentSpec):
    return _resources(_resource_key(spec))


def _resource_key(spec: ExperimentSpec) -> str:
    """Only what the resources depend on, so trials that differ in path or predictor share them."""
    keep = spec.model_dump(include={"robot", "sim", "scene", "arm", "object", "planner"})
    return ExperimentSpec.model_validate(keep).model_dump_json()


class _Trial:
    def __init__(self, spec: ExperimentSpec, trial: int, rng: np.random.Generator, offset: float, recorder, example):
        from dgrasp.sim.world import World

        self.spec, self.trial, self.rng, self.offset, self.recorder = spec, trial, rng, offset, recorder
        self.example: list | None = [] if example else None
        self.horizon_errors: dict[str, float] = {}
        self.res = resources(spec)
        self.world = World(spec, start_offset=offset, visual=True if recorder is not None else None)
        self.phase = "ramp"
        self.failure = ""
        self.detail = ""
        self.success = False
        self.grasp_time = np.nan
        self.plan: InterceptPlan | None = None
        self.last_reason = ""
        self.plans = 0
        self.ik_candidates = self.ik_feasible = 0
        self.ledger = ComputeLedger(self.res.compute_model())
        self.ik = self.res.charged_ik(self.ledger)
        self.plan_wall = 0.0
        self.t_converged = np.nan
        self.t_arrival_refined = np.nan
        self.close_offset = np.nan
        self.lateral_error = np.nan
        self.pred_error = np.nan
        self.actual_at_intercept: np.ndarray | None = None
        self.t_end = np.nan
        self.corrections = 0
        self.predictor = predictor_for(spec)
        self.observer = make_observer(spec, rng, self.world)
        self.pending: list = []  # observations taken, not yet available (perception time charged)
        self.missed_watching = 0
        self.t_gripper = gripper_close_time(spec.gripper.max_opening, spec.object.size, spec.gripper.velocity)

    # -- stepping with bookkeeping --------------------------------------------------------------------------

    def step(self) -> None:
        self.world.step()
        t = self.world.t
        if self.recorder is not None:
            self.recorder(self.world, self.view())
        if self.observer.due(t) and t >= 0 and self.phase not in ("closing", "lifting"):
            obs = self.observer.observe(self.world)
            if obs is not None:
                self.pending.append(obs)
            elif self.phase in ("observing", "thinking"):
                self.missed_watching += 1  # the arm is still parked: a miss here is perception's own
        while self.pending and self.pending[0].ready <= t + 1e-9:
            obs = self.pending.pop(0)
            self.predictor.update(obs.t, obs.x, obs.y)
            if self.example is not None:
                self.example.append(("observation", obs.t, obs.x, obs.y, ""))
        if self.plan is not None and self.plan.chosen is not None:
            self._track_object(t)
        if t > self.spec.sim.max_sim_s:
            raise _Stop(Failure.TIMEOUT, f"sim time budget {self.spec.sim.max_sim_s} s exceeded")

    def view(self) -> TrialView:
        plan = self.plan
        if plan is None or plan.chosen is None:
            return TrialView(self.phase)
        return TrialView(self.phase, plan.chosen.xy, plan.predicted)

    def run_until(self, t_end: float, watch_collisions: bool = False) -> None:
        while self.world.t < t_end - 1e-9:
            self.step()
            if watch_collisions:
                self._check_collisions()

    def _track_object(self, t: float) -> None:
        """Record where the object really is at the planned intercept time."""
        c = self.plan.chosen
        if self.actual_at_intercept is None and t >= c.t:
            self.actual_at_intercept = self.world.object_state().position[:2].copy()

    def _check_collisions(self) -> None:
        w = self.world
        for body, what in ((w.carrier.body, "the carrier"), (w.table, "the table")):
            link = w.arm_touches(body)
            if link:
                raise _Stop(Failure.COLLISION, f"{link} touched {what} at t = {w.t:.3f} s")
        link = w.arm_touches(w.object) if self.phase in ("moving", "descending") else ""
        if link:
            raise _Stop(Failure.COLLISION, f"{link} hit the object while {self.phase} at t = {w.t:.3f} s")

    # -- the trial ------------------------------------------------------------------------------------------

    def go(self) -> None:
        try:
            self._go()
        except _Stop as stop:
            self.fail(stop.reason, stop.detail)

    def _go(self) -> None:
        from dgrasp.sim import moves

        spec, world, res = self.spec, self.world, self.res
        world.arm.reset(res.q_pregrasp)
        moves.open_gripper(world, spec)
        self.run_until(0.0)
        self.phase = "observing"
        planner = res.planner(spec, self.t_gripper, self.ledger)
        observed = 0
        while True:
            self.step()
            if self.predictor.n == observed or not self.predictor.converged():
                observed = self.predictor.n if self.predictor.converged() else observed
                if world.t >= spec.planner.horizon:
                    raise _Stop(self.no_plan_reason(), self.last_reason or "no intercept within the planning horizon")
                continue
            observed = self.predictor.n
            if np.isnan(self.t_converged):
                self.t_converged = world.t
            plan = planner.plan(world.t, self.predictor.predict)
            self.plans += 1
            self.ik_candidates += len(plan.candidates)
            self.ik_feasible += sum(c.feasible for c in plan.candidates)
            self.plan_wall += plan.wall_s
            self.last_reason = plan.reason
            self.think(plan.compute_s)
            if plan.ok:
                self.plan = plan
                break
            if world.t >= spec.planner.horizon:
                raise _Stop(self.no_plan_reason(), plan.reason or "no intercept within the horizon")
        self._execute(plan)

    def think(self, seconds: float) -> None:
        """Let the world run for `seconds` of charged compute before the decision takes effect."""
        phase, self.phase = self.phase, "thinking"
        self.run_until(self.world.t + seconds)
        self.phase = phase

    def no_plan_reason(self) -> Failure:
        """Why no plan was chosen: never converged; candidates refused by their IK budget in some pass (the time it
        wasted is the cause of what followed); or no intercept in time."""
        if np.isnan(self.t_converged):
            return Failure.NOT_CONVERGED
        if self.last_reason.startswith("ik_timeout") or self.ledger.timeouts:
            return Failure.IK_TIMEOUT
        return Failure.NO_FEASIBLE_INTERCEPT

    def _execute(self, plan: InterceptPlan) -> None:
        from dgrasp.sim import moves

        spec, world = self.spec, self.world
        grasp = plan.payload
        c = plan.chosen
        self.predicted_at_intercept = np.asarray(self.predictor.predict(np.array([c.t])))[0]
        self._record_decision(plan)
        self.phase = "moving"
        start = world.t
        world.arm.follow(grasp.transfer.motion, start)
        self.run_until(start + grasp.transfer.duration, watch_collisions=True)
        self.phase = "descending"
        start = world.t
        world.arm.follow(grasp.descent.motion, start)
        self.run_until(start + grasp.descent.duration, watch_collisions=True)
        self.phase = "waiting"
        t_arrive, point = self._wait_for_arrival(c, grasp)
        self.t_arrival_refined = t_arrive
        self.phase = "closing"
        moves.close_gripper(world, spec)
        self.run_until(world.t + self.t_gripper)
        self._measure_close(c, point)
        self.run_until(world.t + CLOSE_SETTLE)
        if not moves.object_in_hand(world, spec):
            raise _Stop(Failure.MISSED, "the object was not between the fingers when they closed")
        before = self.ledger.charged_s
        lift = moves.plan_lift(world, self.ik, spec, c.xy, grasp.yaw, grasp.target[2])
        self.run_until(world.t + self.ledger.charged_s - before)  # the fingers hold while the lift is planned
        self.phase = "lifting"
        if not lift.ok:
            raise _Stop(Failure.UNREACHABLE_LIFT, "no IK for the lift")
        moves.execute(world, lift.motion, step=self.step)
        t_lifted = world.t
        self.run_until(world.t + LIFT_HOLD)
        if not moves.held(world, spec):
            raise _Stop(Failure.DROPPED, "the object slipped out during the lift")
        self.success, self.grasp_time = True, t_lifted

    def _record_decision(self, plan: InterceptPlan) -> None:
        """Prediction error against horizon (vs the carrier's path) and, for an example, the decision's geometry."""
        ahead = plan.now + np.array(HORIZONS)
        predicted = np.asarray(self.predictor.predict(ahead))
        truth = self.world.path.position(ahead)
        for h, err in zip(HORIZONS, np.linalg.norm(predicted - truth, axis=1), strict=True):
            self.horizon_errors[f"pred_err_h{round(h * 100):03d}"] = float(err)
        if self.example is None:
            return
        ts = np.arange(plan.now, plan.now + 3.0, 0.02)
        self.example += [("prediction", t, x, y, "") for t, (x, y) in zip(ts, self.predictor.predict(ts), strict=True)]
        self.example += [("candidate", c.t, c.xy[0], c.xy[1], bool(c.feasible)) for c in plan.candidates]
        self.example.append(("chosen", plan.chosen.t, plan.chosen.xy[0], plan.chosen.xy[1], True))

    def _wait_for_arrival(self, c, grasp) -> tuple[float, np.ndarray]:
        """Wait at the grasp pose until t_gripper before the object's arrival. With refine_arrival, every new
        observation re-times the arrival, and the gripper is shifted (a short straight move, up to
        MAX_CORRECTIONS times) when the predicted crossing point moves more than CORRECT_TOL from it."""
        from dgrasp.sim import moves

        spec, world = self.spec, self.world
        t_arrive, point = c.t, np.asarray(c.xy, dtype=float)
        seen = -1
        while True:
            if spec.planner.refine_arrival and self.predictor.n != seen:
                seen = self.predictor.n
                t_arrive = arrival_time(self.predictor.predict, point, t_arrive, REFINE_WINDOW, 0.002)
                crossing = np.asarray(self.predictor.predict(np.array([t_arrive])))[0]
                if (
                    self.corrections < MAX_CORRECTIONS
                    and np.linalg.norm(crossing - point) > CORRECT_TOL
                    and not world.arm.moving(world.t)
                ):
                    before = self.ledger.charged_s
                    move = moves.plan_transfer(
                        world.arm,
                        self.ik,
                        world.arm.hold_q,
                        (*crossing, grasp.target[2]),
                        grasp.yaw,
                        both_yaws=False,
                    )
                    start = world.t + self.ledger.charged_s - before
                    if move.ok and start + move.duration < t_arrive - self.t_gripper:
                        world.arm.follow(move.motion, start)
                        point, self.corrections = crossing, self.corrections + 1
                        t_arrive = arrival_time(self.predictor.predict, point, t_arrive, REFINE_WINDOW, 0.002)
            if world.t >= t_arrive - self.t_gripper - 1e-9 and not world.arm.moving(world.t):
                return t_arrive, point
            self.step()
            self._check_collisions()

    def _measure_close(self, c, point) -> None:
        """Where the object is, relative to the grasp point, when the fingers reach its width (m):
        along the path (positive: past the point) and across it."""
        pos = self.world.object_state().position[:2] - np.asarray(point)
        along = np.array([np.cos(c.yaw), np.sin(c.yaw)])
        self.close_offset = float(pos @ along)
        self.lateral_error = float(abs(pos[0] * -along[1] + pos[1] * along[0]))
        if self.example is not None:
            obj = self.world.object_state().position
            hand, _ = self.world.arm.ee_pose()
            self.example.append(("object", self.world.t, float(obj[0]), float(obj[1]), ""))
            self.example.append(("gripper", self.world.t, float(hand[0]), float(hand[1]), ""))

    def fail(self, reason: Failure, detail: str) -> None:
        if not self.failure:
            self.failure, self.detail = Failure(reason).value, detail
            self.success = False

    def close(self) -> None:
        self.t_end = self.world.t
        if self.example is not None:
            bx, by, _ = self.world.model.base_xyz
            self.example.append(("robot", 0.0, float(bx), float(by), ""))
            ts = np.arange(0.0, self.t_end, 0.02)
            self.example += [("truth", t, x, y, "") for t, (x, y) in zip(ts, self.world.path.position(ts), strict=True)]
        self.world.close()

    def result(self, wall: float) -> TrialResult:
        spec, c = self.spec, (self.plan.chosen if self.plan is not None else None)
        nan = float("nan")
        if c is not None and self.actual_at_intercept is not None:
            self.pred_error = float(np.linalg.norm(self.predicted_at_intercept - self.actual_at_intercept))
        omega = self.predictor.omega
        return TrialResult(
            trial=self.trial,
            seed=spec.seed,
            path=spec.path.type,
            speed=spec.path.speed,
            success=bool(self.success),
            failure_reason=self.failure,
            grasp_time=float(self.grasp_time),
            t_intercept=c.t if c else nan,
            intercept_x=c.xy[0] if c else nan,
            intercept_y=c.xy[1] if c else nan,
            pred_error=float(self.pred_error),
            plan_wall_s=self.plan_wall,
            observations=self.predictor.n,
            t_converged=float(self.t_converged),
            plans=self.plans,
            ik_candidates=self.ik_candidates,
            ik_feasible=self.ik_feasible,
            compute_charged_s=self.ledger.charged_s,
            ik_solves=self.ledger.solves,
            compute_wall_s=self.ledger.wall_s,
            t_pose_planned=c.t_pose if c else nan,
            t_arrival_planned=c.t if c else nan,
            t_arrival_refined=float(self.t_arrival_refined),
            close_offset=float(self.close_offset),
            lateral_error=float(self.lateral_error),
            corrections=self.corrections,
            start_offset=self.offset,
            omega=float(omega) if omega is not None else nan,
            **self.observer.stats(),
            frames_missed_watching=self.missed_watching,
            sim_s=float(self.t_end),
            wall_s=wall,
            detail=self.detail,
            example=self.example,
            **self.horizon_errors,
        )


class _Stop(Exception):
    def __init__(self, reason: Failure, detail: str):
        self.reason, self.detail = reason, detail
        super().__init__(f"{reason}: {detail}")
