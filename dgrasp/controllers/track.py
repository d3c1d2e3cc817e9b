"""Grasp on the move: meet the object where the arm can match its velocity, then descend, close and lift while
moving with it (pure: step results and the robot's charged kinematics only).

observe → converge (a short-memory local fit by default: it needs no path shape) → choose the earliest meeting
time the arm can make from rest, with the object still reachable for the grasp after it → approach (online
trajectories re-aimed every tick at the meeting point as the prediction changes) → track: each tick aims `lead`
seconds ahead on the predicted path while the height schedule descends → close while tracking → lift while
carrying the object's velocity on, braking to rest → hold.
"""

from __future__ import annotations

import math

import numpy as np

from dgrasp.controllers.approach import Servo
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
from dgrasp.controllers.grasp_frame import (
    SYMMETRY,
    Carry,
    HeightSchedule,
    Target,
    grasp_yaw,
    nearest_equivalent,
)
from dgrasp.controllers.interface import FollowTrajectory, GraspVelocity, Perceive, SetGripper, StepResult
from dgrasp.failures import Failure
from dgrasp.planning.plans import PREGRASP_YAW
from dgrasp.predict import PathPredictor
from dgrasp.predict.change import make_detector
from dgrasp.predict.configure import predictor_for
from dgrasp.predict.frame import in_robot_frame

MIN_LEAD = 0.1  # s: the earliest meeting time tried after the decision
BACK_OFF = 0.015  # m: a descent this far from the object as last seen (the belt changed speed under it) rises again
FOLLOWABLE = 0.85  # a meeting point is taken only where following the object needs at most this of a joint's limit


def track_predictor(spec) -> PathPredictor:
    """The tracking controller's predictor: a polynomial fit of the last `local_memory_s` seconds (it predicts a
    short way ahead on any path), or the predictor section's model; both judged over `converge_horizon`."""
    tr, p = spec.controller.track, spec.predictor
    if tr.predictor == "path":
        base = predictor_for(spec)
        base.horizon, base.converge_std = tr.converge_horizon, tr.converge_std
        return base
    lam = math.exp(-1.0 / (spec.observer.rate_hz * tr.local_memory_s))
    d = tr.local_degree
    return PathPredictor(
        degree=(d, d),
        omega=0.0,
        lam=lam,
        delta=p.delta,
        converge_tol=max(p.converge_tol, tr.converge_std),
        min_observations=max(p.min_observations, 3 * (d + 1)),
        horizon=tr.converge_horizon,
        converge_std=tr.converge_std,
        detector=make_detector(spec),  # predictor.detector: a detected change restarts the local fit too
    )


class TrackController(PhaseController):
    """Grasp while moving with the object; phases OBSERVING, THINKING, MOVING (approach), TRACKING, CLOSING,
    LIFTING."""

    def __init__(self, spec):
        super().__init__(spec, in_robot_frame(track_predictor(spec), spec))
        self.cfg = spec.controller.track
        self.offset = 0.0  # grasp yaw minus predicted heading (rad), re-estimated after new observations
        self._offset_at = -1  # predictor.n of that estimate
        self.t_meet = math.nan
        self.meet_xy = None
        self.next_tick = -math.inf
        self.until = -math.inf
        self.stage = ""
        self.carry: Carry | None = None
        self.yaw = PREGRASP_YAW
        self.reason = ""
        self.error = self.yaw_error = math.inf
        self.on_streak = 0
        self.tick_s = 1.0 / self.cfg.rate_hz
        self.lag = np.zeros(2)  # the latest observation less what the fit predicted for it, before absorbing it (m)

    # -- protocol -------------------------------------------------------------------------------------------

    def reset(self, robot, first: StepResult):
        self.robot = robot
        if not self.take_grasp(robot, to_grip=True):  # held centred, the pads touch where they first meet material
            return None
        # closing across the motion (a lag along it then puts no finger on a cube's top); a cube's other quarter
        # turn only where the wrist cannot hold that yaw (it lags more than an eighth of a turn)
        self.period = SYMMETRY if self.grasp.symmetric else math.pi
        self.servo = Servo(robot, robot.q_pregrasp)
        tr, arm = self.cfg, self.spec.arm
        self.height = HeightSchedule(
            robot.z_grasp,
            robot.z_grasp + self._approach_height(robot),
            tr.descend_speed,
            tr.lift_speed,
            arm.lift_height,
            robot.reference_accel,
        )
        return self.act(first)

    def _approach_height(self, robot) -> float:
        """How far above the grasp height the arm meets the object (m): controller.track.approach_height, raised
        where the fingertips would meet the object below its top (a tall object, or a grasp low on it: an approach
        that ends beside the object would hit it)."""
        top = self.spec.scene.belt_height + (self.spec.object.size if self.grasp.symmetric else self.grasp.height)
        clear = top + robot.fingertip_depth - robot.z_grasp  # the fingertips' height above the grasp height
        return max(self.cfg.approach_height, clear)

    def handlers(self):
        return {
            Phase.RAMP: self._ramp,
            Phase.OBSERVING: self._observing,
            Phase.THINKING: self._thinking,
            Phase.MOVING: self._approach,
            Phase.TRACKING: self._tracking,
            Phase.CLOSING: self._tracking,
            Phase.LIFTING: self._tracking,
        }

    @property
    def committed(self) -> bool:
        return not math.isnan(self.t_meet)

    def gave_up(self) -> Failure:
        return Failure.NOT_CONVERGED if math.isnan(self.t_converged) else Failure.NO_FEASIBLE_INTERCEPT

    def view(self) -> TrialView:
        if self.meet_xy is None:
            return TrialView(self.phase.value)
        ts = np.arange(self.t_meet - 1.0, self.t_meet + 1.0, 0.05)
        return TrialView(self.phase.value, tuple(self.meet_xy), np.asarray(self.predictor.predict(ts)))

    def metrics(self) -> ControllerReport:
        meet = self.meet_xy if self.meet_xy is not None else (math.nan, math.nan)
        t_meet = float(self.t_meet)
        return self.controller_report(
            t_intercept=t_meet, intercept_x=float(meet[0]), intercept_y=float(meet[1]), t_arrival_planned=t_meet
        )

    def observe(self, step: StepResult) -> None:
        """Absorb the step's observations, keeping the latest one's innovation: after a change of speed the short
        fit lags the object, and the sideways error it shows the controller is short by that much."""
        p = self.predictor
        for obs in step.observations:
            if p.fit_n > 0:
                self.lag = np.array([obs.x, obs.y]) - np.asarray(p.inner.predict(np.array([obs.t])))[0]
            p.observe(obs)
        self.observe_yaws(step)

    # -- phases (True: step the world; False: the next phase runs now) ----------------------------------------

    def _ramp(self, t: float, out: list) -> bool:
        if t >= self.start_at - EPS:
            self.phase = Phase.OBSERVING
        return True

    def _observing(self, t: float, out: list) -> bool:
        if t >= self.spec.planner.horizon:
            self.finish(self.gave_up(), self.reason or "no meeting point within the planning horizon")
            return True
        if not self.predictor.converged() or t < self.next_tick - EPS:
            return True
        self.converged_at(t)
        self.next_tick = t + 1.0 / self.cfg.rate_hz
        before = self.robot.ledger.charged_s
        chosen = self._meet(t)
        self.plans += 1
        self.until, self.phase = t + self.robot.ledger.charged_s - before, Phase.THINKING
        self.pending = chosen
        return False

    def _thinking(self, t: float, out: list) -> bool:
        if t < self.until - EPS:
            return True
        self.phase = Phase.OBSERVING
        if self.pending is None:
            return True
        self.t_meet, target = self.pending
        self.meet_xy = target.xyz[:2].copy()
        self.yaw = target.yaw
        cands = ((self.t_meet, *self.meet_xy, True),)
        self.report(Committed(t, self.t_meet, tuple(self.meet_xy), self.predictor.predict, cands))
        self.phase = Phase.MOVING
        return self._retarget(t, out, self.t_meet, target)

    def _meet(self, t: float):
        """The earliest meeting time the arm makes from rest with meet_slack to spare, the object still reachable
        through the grasp after it: (t_meet, target); failing that, the one the arm makes with the most time to
        spare short of the slack (a late sighting costs slack before it costs the grasp); None when it makes none."""
        cfg, servo = self.cfg, self.servo
        window = self.height.descent_s() - cfg.close_above / cfg.descend_speed + self.t_gripper + SETTLE
        t_m, horizon = t + MIN_LEAD, self.robot.meet_horizon if cfg.meet_horizon is None else cfg.meet_horizon
        tight = (-math.inf, None)  # (spare time as a fraction of the approach, (t_meet, target))
        while t_m <= t + horizon:
            target = self._target(t_m, self.height.approach, 0.0)
            self.candidates += 1
            if self._in_workspace(target.xyz, t_m):
                duration, plan, why = servo.time_to(target)
                spare = (t_m - t - servo.tick_cost()) / max(duration, EPS) - 1 if plan is not None else -math.inf
                if plan is not None and servo.goal_ratio <= FOLLOWABLE and spare > max(0.0, tight[0]):
                    later = self._target(t_m + window, self.height.grasp, 0.0)
                    reach, _, _ = servo.goal(later, seed=plan.goal_q)
                    if reach is not None and servo.goal_ratio <= FOLLOWABLE:
                        if spare > cfg.meet_slack:
                            self.feasible += 1
                            return t_m, target
                        tight = (spare, (t_m, target))
                self.reason = why or "the arm cannot meet the object in time"
            t_m += cfg.meet_step
        self.feasible += tight[1] is not None
        return tight[1]

    def _approach(self, t: float, out: list) -> bool:
        if t >= self.t_meet - EPS:
            self.phase = Phase.TRACKING
            return False
        if t < self.next_tick - EPS:
            return True
        target = self._target(self.t_meet, self.height.approach, 0.0)
        tick = self.servo.plan(t, target, self.t_meet)
        self.next_tick = t + 1.0 / self.cfg.rate_hz
        if (
            tick.trajectory is not None
            and tick.start + tick.trajectory.duration <= self.t_meet + 1.0 / self.cfg.rate_hz
        ):
            if np.linalg.norm(target.xyz[:2] - self.meet_xy) > self.cfg.replan_tol:
                self.replans += 1
            self.meet_xy = target.xyz[:2].copy()
            self._command(tick, out)
        return True  # a re-aim that would arrive late is not taken: tracking catches up after the meeting

    def _retarget(self, t: float, out: list, t_goal: float, target: Target) -> bool:
        tick = self.servo.plan(t, target, t_goal)
        self.next_tick = t + 1.0 / self.cfg.rate_hz
        if tick.trajectory is None:
            failure = Failure.LOST_TRACK if self.committed else Failure.NO_FEASIBLE_INTERCEPT
            self.finish(Failure.PLANNER_ERROR if tick.error else failure, f"{tick.reason} at t = {t:.3f} s")
            return True
        self._command(tick, out)
        return True

    def _command(self, tick, out: list) -> None:
        self.servo.commit(tick)
        self.yaw = self.servo.goal_yaw  # the next target's yaw is taken nearest this one: no jump of a quarter turn
        out.append(FollowTrajectory(tick.trajectory, tick.start))

    def _tracking(self, t: float, out: list) -> bool:
        self._events(t, out)
        if self.outcome is not None or t < self.next_tick - EPS:
            return True
        self.next_tick = t + self.tick_s
        z, vz = self.height.at(t)
        if self._hold_descent(t):
            self.height.held += self.tick_s
            z, vz = self.height.at(t)[0], 0.0
        target = self._target(t, z, vz)
        if not self._in_workspace(target.xyz, t):
            self.finish(Failure.LOST_TRACK, f"the object leaves the workspace at t = {t:.3f} s")
            return True
        position, quaternion = self.robot.forward(self.robot.joint_positions())
        yaw = grasp_yaw(quaternion)
        target_yaw = nearest_equivalent(target.yaw, yaw, math.pi)
        if abs(target_yaw - yaw) > self.period / 2:  # the wrist cannot hold it: a cube's nearer quarter turn
            target_yaw = nearest_equivalent(target.yaw, yaw, self.period)
        error = target.xyz - position
        if self.carry is None:
            self.error = float(np.hypot(*error[:2]))
            self.yaw_error = abs(math.degrees(target_yaw - yaw))
            self.on_streak = self.on_streak + 1 if self.error < self.cfg.on_tol else 0
            seen = float(np.hypot(*(error[:2] + self.lag)))  # from the object as last seen, not as fitted
            h = self.height
            if self.on_streak >= 2 and math.isinf(h.t_descend) and h.backed_off(t) and seen < BACK_OFF:
                h.t_descend = t
            elif self.phase == Phase.TRACKING and seen > BACK_OFF and t > h.t_descend:
                h.back_off(t)  # lagging low beside the object hits it: catch up above it, then descend again
        linear = target.velocity + self.cfg.gain * error
        if self.carry is None:  # down no faster than what still stops at the grasp height
            linear[2] = max(linear[2], -math.sqrt(2 * self.height.accel * max(0.0, position[2] - self.height.grasp)))
        yaw_rate = target.yaw_rate + self.cfg.gain * math.remainder(target_yaw - yaw, 2 * math.pi)
        out.append(GraspVelocity(tuple(float(v) for v in linear), float(yaw_rate)))
        return True

    def _hold_descent(self, t: float) -> bool:
        """Whether the descent waits this tick: the fingers are on their way down but the grasp frame is farther
        than close_tol from the object sideways (they would not close there, and going on risks hitting it)."""
        h = self.height
        descending = self.carry is None and h.t_descend < t < h.at_grasp_height()
        return descending and self.error > self.cfg.close_tol

    def _events(self, t: float, out: list) -> None:
        """The grasp's milestones on the height schedule: close, closed, settled (lift), lifted, held."""
        t_close = self.height.at_grasp_height() - self.cfg.close_above / self.cfg.descend_speed
        g = self.spec.gripper
        aligned = self.error < self.cfg.close_tol and self.yaw_error < self.cfg.yaw_tol
        if self.phase == Phase.TRACKING and t >= t_close - EPS and aligned:
            self.phase, self.until = Phase.CLOSING, t + self.t_gripper
            out.append(SetGripper(0.0, g.velocity / 2, g.force))
        elif self.phase == Phase.CLOSING and self.stage == "" and t >= self.until - EPS:
            motion = self.predictor.motion(t, own_heading=False)
            self.report(Closed(motion.xy, motion.heading))
            self.stage, self.until = "settle", t + SETTLE
        elif self.phase == Phase.CLOSING and self.stage == "settle" and t >= self.until - EPS:
            self.report(Settled())
            motion = self.predictor.motion(t, own_heading=False)
            brake = min(self.cfg.brake, self.robot.reference_accel)
            self.carry = Carry(t, motion.xy, motion.velocity, self.yaw, brake)
            self.height.t_lift = t
            self.phase, self.stage = Phase.LIFTING, "lifting"
            out.append(Perceive(False))
            self.until = max(self.height.lift_done(), self.carry.stop) + SETTLE
        elif self.phase == Phase.LIFTING and self.stage == "lifting" and t >= self.until - EPS:
            self.report(Lifted(t))
            self.stage, self.until = "holding", t + LIFT_HOLD
        elif self.phase == Phase.LIFTING and self.stage == "holding" and t >= self.until - EPS:
            self.finish(None)

    # -- the reference ------------------------------------------------------------------------------------------

    def _target(self, t: float, z: float, vz: float) -> Target:
        """The grasp frame over the object predicted at t (after the grasp: carried, braking), at height z."""
        if self.carry is not None:
            xy, v = self.carry.at(t)
            return Target(np.array([*xy, z]), np.array([*v, vz]), self.carry.yaw, 0.0)
        m = self.predictor.motion(t)
        if self.yaws is not None and self._offset_at != self.predictor.n:  # new observations: a new estimate
            self.offset, self._offset_at = self.yaw_offset(self.predictor.predict), self.predictor.n
        yaw = nearest_equivalent(m.heading + self.offset, self.yaw, math.pi)
        return Target(np.array([*m.xy, z]), np.array([*m.velocity, vz]), yaw, m.heading_rate)

    def _in_workspace(self, xyz: np.ndarray, t: float) -> bool:
        """Whether the grasp frame's target at t (robot frame) lies over the table, object margin inside."""
        (x0, x1), (y0, y1) = self.spec.scene.table_x, self.spec.scene.table_y
        m = self.spec.object.footprint
        x, y = self.predictor.to_world(xyz[:2], t)
        return bool(x0 + m < x < x1 - m and y0 + m < y < y1 - m)
