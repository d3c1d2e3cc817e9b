"""The paper's interception controller as an explicit state machine (pure: it sees the world only through the
environment's step results and the robot's charged kinematics).

observe → converge → plan (charged; the world runs while it thinks) → move above the intercept → descend → wait,
re-timing the close from new observations and shifting the gripper when the predicted crossing point moves →
close when the passing object's material allows (closing.py; t_gripper before its arrival for the cube and other
shapes that are as wide at the grasp point as anywhere) → squeeze → plan the lift (charged) → lift → hold.

When the prediction moves beyond what the wait can absorb (replan.py: the object would come before the gripper is
down, or pass beside it), the controller re-plans from where the arm is (up to planner.max_replans times): at the
end of the transfer instead of descending, or, once down, by lifting back to the hover height first.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from dgrasp.controllers.base import (
    EPS,
    LIFT_HOLD,
    SETTLE,
    Closed,
    Committed,
    ControllerReport,
    Lifted,
    Phase,
    PhaseController,
    Settled,
    TrialView,
)
from dgrasp.controllers.grasp_frame import SYMMETRY
from dgrasp.controllers.interface import FollowTrajectory, Perceive, SetGripper, StepResult
from dgrasp.controllers.provisional import PROVISIONAL_MARGIN, ConvergenceGate
from dgrasp.controllers.refine import ArrivalRefiner
from dgrasp.controllers.replan import drift, from_here, lateral_tolerance
from dgrasp.failures import Failure
from dgrasp.planning.closing import CloseSchedule, centre_need, close_schedule, turning_lag
from dgrasp.planning.interception import InterceptPlan, InterceptPlanner
from dgrasp.planning.plans import PREGRASP_YAW
from dgrasp.planning.trapezoid import gripper_close_time
from dgrasp.predict.configure import predictor_for
from dgrasp.predict.frame import in_robot_frame

CHECK_STD = 0.01  # m: a committed plan is judged broken only by a prediction this certain at the arrival
LATE_CLOSE = 0.05  # s: closing this much later than the object's arrival needs may still catch it


class InterceptController(PhaseController):
    """The paper's pipeline (Algorithm 4) with dgrasp's arrival refinement; phases are `Phase` members."""

    def __init__(self, spec):
        super().__init__(spec, in_robot_frame(predictor_for(spec), spec))
        self.plan: InterceptPlan | None = None  # committed
        self.pending: InterceptPlan | None = None  # planned, being thought about
        self.observed = 0
        self.until = -np.inf
        self.stage = ""
        self.motion_end = -np.inf
        self.last_reason = ""
        self.refiner: ArrivalRefiner | None = None
        self.schedule: CloseSchedule | None = None  # when to close, from entering WAITING
        self.lift = None
        self.drift = None  # how the prediction saw the committed plan when it broke (replan.Drift); None: it holds
        self.start_q = None  # joints a re-plan starts from (None: the pre-grasp pose)
        self.checked = -1  # observations when the plan was last checked

    def handlers(self):
        return {
            Phase.RAMP: self._ramp,
            Phase.OBSERVING: self._observing,
            Phase.THINKING: self._thinking,
            Phase.MOVING: self._moving,
            Phase.DESCENDING: self._descending,
            Phase.WAITING: self._waiting,
            Phase.CLOSING: self._closing,
            Phase.LIFTING: self._lifting,
        }

    # -- the controller protocol ---------------------------------------------------------------------------

    def reset(self, robot, first: StepResult):
        self.robot = robot
        if not self.take_grasp(robot, to_grip=True):  # the planner keeps time for the longest close (to the grip)
            return None
        need, g = centre_need(self.grasp.sweep), self.spec.gripper  # or to the span at the point, when narrower
        if not self.grasp.symmetric and 0 < need < g.max_opening:
            self.t_gripper = max(self.t_gripper, gripper_close_time(g.max_opening, need, g.velocity))
        self.hold_q = np.asarray(robot.q_pregrasp, dtype=float)
        self.planner = self._planner(robot)
        self.gate = ConvergenceGate(self.predictor, self._reachable, self.spec.planner.provisional)
        return self.act(first)

    @property
    def replan_due(self) -> str:
        """Why the committed plan no longer holds ("": it does)."""
        return "" if self.drift is None else self.drift.broken

    @property
    def committed(self) -> bool:
        """A plan is being carried out (not while the arm holds to re-plan)."""
        return self.plan is not None and self.start_q is None

    def gave_up(self) -> Failure:
        """Never converged; a committed plan given up and never replaced; candidates refused by their IK budget in
        some pass (the time it wasted is the cause of what followed); or no intercept in time."""
        if np.isnan(self.t_converged):
            return Failure.NOT_CONVERGED
        if self.plan is not None:
            return Failure.PLAN_ABANDONED
        if self.last_reason.startswith("ik_timeout") or self.robot.ledger.timeouts:
            return Failure.IK_TIMEOUT
        return Failure.NO_FEASIBLE_INTERCEPT

    def view(self) -> TrialView:
        if self.plan is None or self.plan.chosen is None:
            return TrialView(self.phase.value)
        return TrialView(self.phase.value, self.plan.chosen.xy, self.plan.predicted)

    def metrics(self) -> ControllerReport:
        refiner = self.refiner
        refined = (
            {"t_arrival_refined": refiner.t_arrival_refined, "corrections": refiner.corrections} if refiner else {}
        )
        c = self.plan.chosen if self.plan is not None else None
        if c is None:
            return self.controller_report(**refined)
        x, y = self.predictor.to_world(c.xy, c.t)
        return self.controller_report(
            t_intercept=c.t, intercept_x=x, intercept_y=y, t_pose_planned=c.t_pose, t_arrival_planned=c.t, **refined
        )

    # -- phases: each returns True when the world must step, False to run the next phase now ----------------

    def _wait(self, t: float) -> bool:
        return t < self.until - EPS

    def _ramp(self, t: float, out: list) -> bool:
        if t < self.start_at - EPS:
            return True
        self.phase = Phase.OBSERVING
        return True

    def _observing(self, t: float, out: list) -> bool:
        p = self.predictor
        if p.n == self.observed or not self.gate.ready():
            self.observed = p.n if self.gate.ready() else self.observed
            if t >= self.spec.planner.horizon:
                self.finish(self.gave_up(), self.last_reason or "no intercept within the planning horizon")
            return True
        self.observed = p.n
        self.converged_at(t)
        self.planner.yaw_offset = self.yaw_offset(p.predict)
        extra = PROVISIONAL_MARGIN if self.gate.provisional else 0.0  # time down at the point to follow its moves
        self.planner.margin = self.spec.planner.margin + extra
        plan = self.planner.plan(t, p.predict)
        self.count_plan(plan.candidates, plan.wall_s)
        self.last_reason = plan.reason
        self.pending, self.until, self.phase = plan, t + plan.compute_s, Phase.THINKING
        return False

    def _thinking(self, t: float, out: list) -> bool:
        if self._wait(t):
            return True
        plan, self.phase = self.pending, Phase.OBSERVING
        if plan.ok:
            self._commit(plan, t, out)
            return False
        if t >= self.spec.planner.horizon:
            self.finish(self.gave_up(), plan.reason or "no intercept within the horizon")
        return True

    def _commit(self, plan: InterceptPlan, t: float, out: list) -> None:
        self.replans += self.plan is not None
        self.drift, self.start_q = None, None
        self.plan = plan
        c = plan.chosen
        candidates = tuple((k.t, k.xy[0], k.xy[1], bool(k.feasible)) for k in plan.candidates)
        self.report(Committed(plan.now, c.t, c.xy, self.predictor.predict, candidates))
        self.phase = Phase.MOVING
        self._follow(plan.payload.transfer.motion, t, out)

    def _follow(self, motion, start: float, out: list) -> None:
        out.append(FollowTrajectory(motion, start))
        self.hold_q, self.motion_end = motion.q1.copy(), start + motion.duration
        self.until = start + motion.duration

    def _moving(self, t: float, out: list) -> bool:
        if self._wait(t):
            self._check(self.motion_end + self.plan.payload.descent.duration)
            return True
        if self.replan_due:
            return False if self._shift(t, out) else self._replan()
        self.phase = Phase.DESCENDING
        self._follow(self.plan.payload.descent.motion, t, out)
        return False

    def _descending(self, t: float, out: list) -> bool:
        if self._wait(t):
            return True
        self.phase = Phase.WAITING
        c = self.plan.chosen
        self.refiner = ArrivalRefiner(self.spec, self.predictor, self.robot, c.t, c.xy, self.plan.payload)
        self.schedule = self._closing_schedule(c.t)
        return False

    def _closing_schedule(self, t_arrive: float) -> CloseSchedule:
        """When to close on the passing object (dgrasp/closing.py), from its predicted speed at the arrival and the
        side that leads; for a symmetric grasp t_gripper before the arrival (the cube's rule), later on a cube that
        turns (closing.turning_lag); the width's time when no close touches the object (it does not pass)."""
        g = self.spec.gripper
        if self.grasp.symmetric:
            turn = self.predictor.motion(t_arrive).heading_rate
            return CloseSchedule(self.t_gripper - turning_lag(self.grasp.width, g.velocity, turn), self.t_gripper)
        if not self.grasp.sweep:
            return CloseSchedule(self.t_gripper, self.t_gripper)
        passing = self.predictor.speed(t_arrive)
        schedule = close_schedule(self.grasp.sweep, passing, self._leading(), g.max_opening, g.velocity)
        width = gripper_close_time(g.max_opening, self.grasp.width, g.velocity)
        return schedule or CloseSchedule(width, width)

    def _leading(self) -> int:
        """Which side of the object (along the grasp frame's x axis) meets the fingers first: +1 (its +s side), −1,
        or 0 when its yaw is not seen or seen only modulo a half turn. From the latest observed yaw and the
        predicted heading at that observation's time: a carrier that turns the object turns it with its heading."""
        samples = self.yaws.samples if self.yaws is not None else ()
        if not samples or self.yaw_period < 2 * math.pi:
            return 0
        t, yaw = samples[-1]
        heading = float(self.predictor.motion_headings(np.array([t]))[0])
        along = math.cos(heading - (yaw + self.grasp.angle + math.pi / 2))  # the object frame's +s, table frame
        return 0 if abs(along) < 0.5 else (1 if along > 0 else -1)

    def _waiting(self, t: float, out: list) -> bool:
        refiner = self.refiner
        lead, provisional = self.schedule.lead, self.gate.provisional
        move = refiner.refine(t, self.hold_q, moving=t < self.motion_end, t_gripper=lead, provisional=provisional)
        if move is not None:
            motion, start = move
            self._follow(motion, start, out)
        if t >= refiner.t_arrive - self.schedule.lead - EPS and not t < self.motion_end:
            if self._check(t):
                return self._lift_to_replan(t, out)
            refiner.t_arrival_refined = refiner.t_arrive
            self.phase, self.stage = Phase.CLOSING, "squeeze"
            g = self.spec.gripper
            out += [Perceive(False), SetGripper(0.0, g.velocity / 2, g.force)]
            self.until = t + self.schedule.duration
            return False
        return True

    # -- re-planning after commitment (replan.py) -------------------------------------------------------------

    def _check(self, ready: float) -> bool:
        """After a new observation: does the committed grasp still hold, by a prediction certain enough at the
        arrival (CHECK_STD, from a fit of min_observations at least)? Sets `drift` (why not) while re-plans
        are left; True when one is due. `ready` is when the gripper is down (s)."""
        p = self.predictor
        spec = self.spec
        if self.replans >= spec.planner.max_replans or p.n == self.checked or p.fit_n < p.min_observations:
            return bool(self.replan_due)
        self.checked = p.n
        c, waiting = self.plan.chosen, self.phase == Phase.WAITING
        point, guess = (self.refiner.point, self.refiner.t_arrive) if waiting else (c.xy, c.t)  # where the hand is
        lead = self.schedule.lead if waiting else self.t_gripper
        seen = drift(p.predict, point, guess, ready, lead, lateral_tolerance(spec), LATE_CLOSE)
        if seen.sideways and self.phase == Phase.MOVING and self.gate.provisional:
            return False  # a provisional path moves sideways as it settles: the waiting hand follows it
        if seen.broken and float(p.uncertainty(np.array([seen.t_arrive]))[0]) <= CHECK_STD:
            self.drift = seen
        return bool(self.replan_due)

    def _shift(self, t: float, out: list) -> bool:
        """The path now passes beside the waiting point but the object still comes when planned: at the hover
        height, move to where the path now crosses and wait there for the same arrival (a re-plan from here,
        charged). False when the move would not be down in time (a full re-plan follows)."""
        seen, c = self.drift, self.plan.chosen
        if not seen.sideways:
            return False
        before = self.robot.ledger.charged_s
        reach = self.robot.reach(np.asarray(seen.crossing, dtype=float), self.plan.payload.yaw, q_start=self.hold_q)
        start = t + self.robot.ledger.charged_s - before
        ready = start + reach.duration + self.t_gripper + self.spec.planner.margin
        if not reach.feasible or not ready <= seen.t_arrive:
            return False
        chosen = replace(c, t=float(seen.t_arrive), xy=(float(seen.crossing[0]), float(seen.crossing[1])))
        self.plan = replace(self.plan, chosen=chosen, payload=reach.payload)
        self.replans += 1
        self.drift = None
        self.report(Committed(t, chosen.t, chosen.xy, self.predictor.predict, ((chosen.t, *chosen.xy, True),)))
        self._follow(reach.payload.transfer.motion, start, out)
        return True

    def _replan(self) -> bool:
        """At a hover pose: plan again from these joints (the next observing pass, charged as any)."""
        self.start_q = self.hold_q.copy()
        self.last_reason = f"re-plan: {self.replan_due}"
        self.phase, self.observed = Phase.OBSERVING, -1
        return False

    def _lift_to_replan(self, t: float, out: list) -> bool:
        """Down at the grasp point, the object will not come between the fingers: rise to the hover height (a
        charged vertical move), then re-plan there."""
        before = self.robot.ledger.charged_s
        z = self.plan.payload.target[2]
        up = self.robot.plan_vertical(self.hold_q, self.refiner.point, z, self.spec.arm.hover, self.plan.payload.yaw)
        if not up.ok:
            self.drift = None
            return True
        self.phase = Phase.MOVING
        self._follow(up.motion, t + self.robot.ledger.charged_s - before, out)
        return False

    def _reach(self, xy, yaw):
        """A candidate's grasp plan from the pre-grasp pose, or from where a re-plan starts."""
        if self.start_q is None:
            return self.robot.reach(xy, yaw)
        return self.robot.reach(xy, yaw, q_start=self.start_q)

    def _reachable(self, points: np.ndarray, ts: np.ndarray) -> np.ndarray:
        """Which predicted points (robot frame, at times ts) lie in the t_pose table's reach and the workspace."""
        yaws = np.full(len(ts), PREGRASP_YAW)
        return np.isfinite(self._t_pose_xy(points, yaws)) & self.planner.in_workspace(points, ts)

    def _t_pose_xy(self, points, yaws):
        return from_here(self.robot.t_pose.at, self.start_q)(points, yaws)

    def _closing(self, t: float, out: list) -> bool:
        if self._wait(t):
            return True
        grasp = self.plan.payload
        if self.stage == "squeeze":
            self.report(Closed(np.asarray(self.refiner.point, dtype=float), self.plan.chosen.heading))
            self.stage, self.until = "settle", t + SETTLE
            return False
        if self.stage == "settle":
            self.report(Settled())  # the recorder ends the trial here if the object is not between the fingers
            before = self.robot.ledger.charged_s
            z = grasp.target[2]
            xy = self.refiner.point  # where the waiting hand was when it closed
            q = self.robot.joint_positions()
            self.lift = self.robot.plan_vertical(q, xy, z, z + self.spec.arm.lift_height, grasp.yaw)
            self.stage, self.until = "planning lift", t + self.robot.ledger.charged_s - before
            return False
        self.phase, self.stage = Phase.LIFTING, "lifting"
        if not self.lift.ok:
            self.finish(Failure.UNREACHABLE_LIFT, "no IK for the lift")
            return True
        self._follow(self.lift.motion, t, out)
        return False

    def _lifting(self, t: float, out: list) -> bool:
        if self._wait(t):
            return True
        if self.stage == "lifting":
            self.report(Lifted(t))
            self.stage, self.until = "holding", t + LIFT_HOLD
            return False
        self.finish(None)
        return True

    # -- set-up ---------------------------------------------------------------------------------------------

    def _planner(self, robot) -> InterceptPlanner:
        spec, p = self.spec, self.spec.planner
        (x0, x1), (y0, y1) = spec.scene.table_x, spec.scene.table_y
        margin = spec.object.footprint
        grasp = self.grasp
        half = (spec.object.size / 2,) * 2 if grasp.symmetric else tuple(grasp.half)

        def in_workspace(points: np.ndarray, times: np.ndarray) -> np.ndarray:
            x, y = self.predictor.to_world(points, times).T
            return (x > x0 + margin) & (x < x1 - margin) & (y > y0 + margin) & (y < y1 - margin)

        return InterceptPlanner(
            t_pose=robot.t_pose,
            t_pose_xy=self._t_pose_xy,
            t_gripper=self.t_gripper,
            horizon=p.horizon,
            dt=p.dt,
            k=p.k,
            spacing=p.spacing,
            margin=p.margin,
            reach=self._reach,
            compute=robot.ledger,
            in_workspace=in_workspace,
            headings=self.predictor.headings,
            yaw_period=SYMMETRY if grasp.symmetric else None,
            reference_yaw=PREGRASP_YAW,
            object_half=half,
            opening=spec.gripper.max_opening,
            finger=robot.finger_footprint,
        )
