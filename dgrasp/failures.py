"""Why a trial failed: one enum, one meaning per member. trials.csv's `failure_reason` holds its value ("" on
success); the README's list, the plots' colours and the report's tables all come from here."""

from __future__ import annotations

from enum import Enum


class Failure(str, Enum):
    """A trial's failure reason. `Failure.X.value` is what trials.csv records; `Failure.X.meaning` says what it is."""

    NOT_CONVERGED = "not_converged"
    NO_FEASIBLE_INTERCEPT = "no_feasible_intercept"
    IK_TIMEOUT = "ik_timeout"
    MISSED = "missed"
    DROPPED = "dropped"
    LOST_TRACK = "lost_track"
    COLLISION = "collision"
    UNGRASPABLE = "ungraspable"
    UNREACHABLE_LIFT = "unreachable_lift"
    OUT_OF_WORKSPACE = "out_of_workspace"
    DIVERGED = "diverged"
    TIMEOUT = "timeout"
    NOT_ATTEMPTED = "not_attempted"
    WALL_TIMEOUT = "wall_timeout"
    CRASH = "crash"
    ERROR = "error"
    PLANNER_ERROR = "planner_error"  # last: a reason's place sets its colour in the figures (keep the others')
    NEVER_SEEN = "never_seen"  # after the others: a reason's place sets its colour
    PLAN_ABANDONED = "plan_abandoned"

    @property
    def meaning(self) -> str:
        return MEANINGS[self]

    def __str__(self) -> str:
        return self.value


MEANINGS = {
    Failure.NOT_CONVERGED: "the predictor never converged within the planning horizon, so no plan was made",
    Failure.NO_FEASIBLE_INTERCEPT: "the predictor converged, but no candidate could be reached in time before the "
    "object left the reachable window or the horizon ended",
    Failure.IK_TIMEOUT: "no plan was made, and candidates were refused because their IK ran out of its time budget "
    "(planner.ik_timeout, in charged time): the time it took is why the object got away",
    Failure.MISSED: "the fingers closed, but the object was not between them (or it passed the waiting gripper)",
    Failure.DROPPED: "the object was grasped but slipped out during the lift or the hold",
    Failure.LOST_TRACK: "the tracking controller lost the object: it left the reachable region before the grasp",
    Failure.COLLISION: "the arm touched the table or the carrier, or hit the object while approaching",
    Failure.UNGRASPABLE: "no top-down grasp fits the object (too wide for the opening, or too heavy for the grip)",
    Failure.UNREACHABLE_LIFT: "the object was held but no IK answer exists for the lift",
    Failure.OUT_OF_WORKSPACE: "the object left the table (knocked or flung off its carrier)",
    Failure.DIVERGED: "the physics produced non-finite numbers",
    Failure.TIMEOUT: "the trial used up its sim-time budget (sim.max_sim_s)",
    Failure.NOT_ATTEMPTED: "the controller never tried to grasp (a watch-only controller, for example)",
    Failure.WALL_TIMEOUT: "the trial's worker gave no result within the wall-clock limit; the batch went on",
    Failure.CRASH: "the trial's worker process died (the batch went on)",
    Failure.ERROR: "an exception inside dgrasp while running the trial (a bug: the detail column has it)",
    Failure.PLANNER_ERROR: "a library the controller plans with (the online trajectory generator, a solver) "
    "failed on the trial's state; the trial ended there and keeps what it measured (the detail names the error)",
    Failure.NEVER_SEEN: "the observer never saw the object (out of the camera's view or hidden for the whole trial), "
    "so nothing could be predicted or planned",
    Failure.PLAN_ABANDONED: "a committed plan was given up because the prediction moved (the object would come "
    "before the gripper was down, or pass beside it), and no new meeting was found before the object got away",
}

REASONS = tuple(f.value for f in Failure)


def markdown_list() -> str:
    """The README's list of failure reasons."""
    return "".join(f"- `{f.value}`: {f.meaning}.\n" for f in Failure)
