"""What every controller is: a state machine over the environment's steps, with the records it reports.

A controller sees only what the robot may know: each StepResult (clock, new observations, whether its trajectory
still runs, until when its planning thread is busy) and the robot's own kinematics (`Robot`, every solve charged
to the sim clock). It never touches the world. It reports decisions (typed records below) that the recorder turns
into trials.csv columns, and says when it is finished and why.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any, Protocol

import numpy as np

from dgrasp.controllers.interface import Command, StepResult
from dgrasp.failures import Failure


class Phase(str, Enum):
    """The phases a trial goes through; `str` values are what renders and logs show."""

    RAMP = "ramp"
    OBSERVING = "observing"
    THINKING = "thinking"
    MOVING = "moving"
    DESCENDING = "descending"
    WAITING = "waiting"
    TRACKING = "tracking"
    CLOSING = "closing"
    LIFTING = "lifting"
    DONE = "done"


WATCHING = (Phase.RAMP, Phase.OBSERVING, Phase.THINKING)  # the arm is parked: the robot only watches
EPS = 1e-9  # s: a wait "until T" ends at the first step at or after T − EPS
SETTLE = 0.1  # s after the fingers reach the object (its width, or its grip) for them to squeeze, before the lift
LIFT_HOLD = 0.3  # s held at lift height before the grasp is judged
NAN = float("nan")


class Robot(Protocol):
    """The robot's own kinematics as a controller may use them (implemented in dgrasp/sim/kinematics.py)."""

    q_pregrasp: np.ndarray
    z_grasp: float
    reference_accel: float  # the grasp frame's acceleration a tracking reference may ask of the arm (m/s²)
    meet_horizon: float  # the latest meeting time worth trying after a decision, for this arm (s)
    t_pose: Any  # the t_pose table: t_pose(y) along the pre-grasp line, t_pose.at(points, yaws) anywhere (s)
    finger_footprint: tuple[float, float]
    fingertip_depth: float  # how far the fingertips reach below the grasp frame (m)
    grasp: Any  # the object's synthesised grasp (dgrasp/grasp.py Grasp), or Ungraspable
    ledger: Any  # the trial's ComputeLedger: read-only for controllers

    def reach(self, xy: np.ndarray, yaw: float) -> Any: ...  # a candidate's grasp plan, within planner.ik_timeout

    def plan_transfer(self, q_start, xyz, yaw: float, both_yaws: bool = True) -> Any: ...

    def plan_vertical(self, q_start, xy, z_from: float, z_to: float, yaw: float) -> Any: ...

    def joint_positions(self) -> np.ndarray: ...  # proprioception (rad)


# -- decisions: what a controller reports, for the recorder ----------------------------------------------------


@dataclass(frozen=True)
class Committed:
    """The controller commits to meeting the object at trial time `t` (s) at (x, y) (m), decided at `now` (s).
    `predict` is the prediction at this instant (valid only while the recorder handles this record); `candidates`
    are the points it weighed, as (t, x, y, feasible)."""

    now: float
    t: float
    xy: tuple[float, float]
    predict: Callable[[np.ndarray], np.ndarray]
    candidates: tuple[tuple[float, float, float, bool], ...] = ()


@dataclass(frozen=True)
class Closed:
    """The fingers have reached the object's width at the grasp point (x, y) (m); `heading` is the path's direction
    there (rad), along which the recorder measures how early or late the object is."""

    point: np.ndarray
    heading: float


@dataclass(frozen=True)
class Settled:
    """The fingers have squeezed: the object should now be between them."""


@dataclass(frozen=True)
class Lifted:
    """The lift has ended at sim time t (s): the grasp time, if the object is then held."""

    t: float


Decision = Committed | Closed | Settled | Lifted


@dataclass(frozen=True)
class ControllerReport:
    """A controller's own columns of trials.csv (composed into dgrasp.trial.recorder.TrialResult): the meeting it
    chose, what its planning cost and counted, and its predictor's state. Times are sim seconds from the first
    observation; positions (m) in the table frame; omega in rad/s."""

    t_intercept: float = NAN  # the chosen meeting time
    intercept_x: float = NAN
    intercept_y: float = NAN
    plan_wall_s: float = 0.0  # wall seconds the planner took (not charged: the ledger charges the modelled cost)
    observations: int = 0
    t_converged: float = NAN  # when the predictor first converged
    plans: int = 0  # planning passes
    ik_candidates: int = 0  # candidates weighed in all passes
    ik_feasible: int = 0  # of which reachable in time
    t_pose_planned: float = NAN  # the chosen candidate's move time
    t_arrival_planned: float = NAN  # when the object was planned to arrive
    t_arrival_refined: float = NAN  # the arrival as refined while waiting
    corrections: int = 0  # refinements of the waiting pose
    replans: int = 0  # commitments after the first
    omega: float = NAN  # the predictor's ω
    t_change_detected: float = NAN  # the change detector's first alarm
    detections: int = 0  # its alarms


@dataclass
class Outcome:
    """How a controller finished: `failure` None claims success (the recorder judges it), else the reason."""

    failure: Failure | None
    detail: str = ""


@dataclass
class TrialView:
    """What a renderer may show after each step: the phase and, once decided, the intercept (x, y) and the
    predicted path at the decision (N, 2)."""

    phase: str
    intercept: tuple[float, float] | None = None
    predicted: np.ndarray | None = None


class Controller(ABC):
    """Base of every controller: `reset` once, then after every step `observe` (absorb what was seen) and `act`
    (decide; return commands or None). Decisions go to `report` at once (the recorder may end the trial there);
    `outcome` is set when finished."""

    yaw_period = math.pi  # what the latest observed yaw is known modulo (rad): π until an observer says 2π

    def __init__(self, spec):
        self.spec = spec
        self.phase = Phase.RAMP
        self.outcome: Outcome | None = None
        self.report: Callable[[Decision], None] = lambda decision: None  # the recorder's, set by the trial
        # when planning may start (s): at the first observation, or (base.wait) once the base is at rest
        self.start_at = max(0.0, spec.base.stop_at) if spec.base.wait and spec.base.stop_at is not None else 0.0

    @abstractmethod
    def reset(self, robot: Robot, first: StepResult) -> Command | Sequence[Command] | None:
        """Start a trial; `first` is the step result at the start of the ramp."""

    def observe(self, step: StepResult) -> None:  # noqa: B027 - a controller that ignores observations may keep it
        """Absorb the observations of a step (no decisions here)."""

    @abstractmethod
    def act(self, step: StepResult) -> Command | Sequence[Command] | None:
        """Decide after a step; return what to do next (None: carry on)."""

    def take_grasp(self, robot, to_grip: bool = False) -> bool:
        """Adopt the robot's synthesised grasp of the object (dgrasp/grasp.py): `grasp`, `t_gripper` (until the
        fingers reach the object's width; with `to_grip`, until the pads reach its grip where that is narrower: for
        a hand that holds the object centred, and as the longest close a waiting hand may need) and the yaw
        estimator `yaws`. False, the trial finished as `ungraspable`, when there is none."""
        from dgrasp.planning.grasp import Ungraspable
        from dgrasp.planning.trapezoid import gripper_close_time
        from dgrasp.predict.yaw import YawOffset

        self.grasp = robot.grasp
        if isinstance(self.grasp, Ungraspable):
            self.finish(Failure.UNGRASPABLE, self.grasp.detail)
            return False
        g = self.spec.gripper
        width = self.spec.object.size if self.grasp.symmetric else self.grasp.width
        if to_grip and not self.grasp.symmetric and self.grasp.grip < width:
            width = self.grasp.grip
        self.t_gripper = gripper_close_time(g.max_opening, width, g.velocity)
        self.yaws = None if self.grasp.symmetric else YawOffset(self.grasp.yaw_offset)
        return True

    def observe_path(self, step: StepResult) -> None:
        """Absorb a step's observations into `self.predictor` (a RobotFrame) and the yaw estimator."""
        for obs in step.observations:
            self.predictor.observe(obs)
        self.observe_yaws(step)

    def observe_yaws(self, step: StepResult) -> None:
        if self.yaws is not None:
            for obs in step.observations:
                self.yaws.update(obs.t, obs.yaw)
                self.yaw_period = obs.yaw_period

    def yaw_offset(self, predict) -> float:
        """Grasp yaw minus the predicted heading (rad): 0 for the cube, whose grasp follows the heading."""
        return 0.0 if self.yaws is None else self.yaws.estimate(predict)

    def finish(self, failure: Failure | None, detail: str = "") -> None:
        if self.outcome is None:
            self.outcome = Outcome(failure, detail)

    @property
    def committed(self) -> bool:
        """Whether the controller has committed to a grasp (the arm is on its way)."""
        return False

    def gave_up(self) -> Failure:
        """Why the object got away before the controller committed (used when the trial ends that way)."""
        return Failure.NOT_ATTEMPTED

    def view(self) -> TrialView:
        """What a renderer may show now (the phase; a controller that decides an intercept adds it)."""
        return TrialView(self.phase.value)

    def metrics(self) -> ControllerReport:
        """The controller's own columns of trials.csv."""
        return ControllerReport()


class PhaseController(Controller):
    """A controller that predicts the path and runs a phase machine: `handlers()` maps each Phase to a function of
    (sim time t, the commands to send) that returns True when the world must step, False to run the next phase at
    once. It owns the counts every such controller reports (`controller_report`)."""

    def __init__(self, spec, predictor):
        super().__init__(spec)
        self.predictor = predictor  # a RobotFrame around a PathPredictor
        self.t_converged = NAN
        self.plans = self.candidates = self.feasible = self.replans = 0
        self.plan_wall = 0.0
        self._handlers = self.handlers()

    @abstractmethod
    def handlers(self) -> dict[Phase, Callable[[float, list], bool]]:
        """The handler of each phase the controller passes through."""

    def observe(self, step: StepResult) -> None:
        self.observe_path(step)

    def act(self, step: StepResult) -> Command | Sequence[Command] | None:
        """Run the phase machine at the step's time until a phase needs the world to move on."""
        out: list = []
        handlers = self._handlers
        while self.outcome is None and not handlers[self.phase](step.t, out):
            pass
        return tuple(out) or None

    def converged_at(self, t: float) -> None:
        """Note the predictor's first convergence (sim s)."""
        if math.isnan(self.t_converged):
            self.t_converged = t

    def count_plan(self, candidates: Sequence, wall_s: float) -> None:
        """Count a planning pass: its candidates (each with `feasible`) and its wall time (s)."""
        self.plans += 1
        self.candidates += len(candidates)
        self.feasible += sum(c.feasible for c in candidates)
        self.plan_wall += wall_s

    def controller_report(self, **decision: float) -> ControllerReport:
        """The counts and the predictor's state, with the controller's own `decision` fields."""
        p = self.predictor
        return ControllerReport(
            plan_wall_s=self.plan_wall,
            observations=p.n,
            t_converged=float(self.t_converged),
            plans=self.plans,
            ik_candidates=self.candidates,
            ik_feasible=self.feasible,
            replans=self.replans,
            omega=float(p.omega) if p.omega is not None else NAN,
            t_change_detected=p.detector.first if p.detector is not None else NAN,
            detections=len(p.detections),
            **decision,
        )
