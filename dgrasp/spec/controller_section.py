"""The controllers' sections of a spec: the interception planner's (planner), the tracking controller's
(controller.track) and the choice of controller (controller). Units in each field's doc (SI; angles as said)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, Strict, field_validator

from dgrasp import registry
from dgrasp.spec.types import Int, Num, Section

IK_CALL_S = 0.0005  # s per IK solve: the median of a solve on the reference machine (0.35–0.45 ms), rounded up


class PlannerSpec(Section):
    horizon: Annotated[Num, Field(gt=0, le=120)] = Field(30.0, description="Planning timeline length (s).")
    dt: Annotated[Num, Field(ge=0.001, le=1)] = Field(0.01, description="Planning timeline step (s).")
    k: Annotated[Int, Field(ge=1, le=256)] = Field(8, description="IK candidates sampled per plan.")
    spacing: Annotated[Num, Field(gt=0, le=0.5)] = Field(
        0.02, description="Distance between consecutive candidates along the predicted path (m)."
    )
    ik_timeout: Annotated[Num, Field(gt=0, le=5)] = Field(
        0.05,
        description="IK time limit per candidate, m (s), in charged time: a candidate whose solves would exceed it "
        "is refused as `ik_timeout`.",
    )
    ik_solver: Literal["pybullet", "trac_ik"] = Field(
        "pybullet", description="IK solver: PyBullet's, or TRAC-IK (optional extra .[tracik]); both verified by FK."
    )
    tpose_table: Literal["auto"] | str = Field(
        "auto", description="t_pose table: a tpose.csv path, or auto (find or build a cached one)."
    )
    tpose_grid: Literal["auto", "line", "plane"] = Field(
        "auto",
        description="Where the t_pose table is measured: line (along the pre-grasp x, the paper's), plane (over the "
        "table at every grasp yaw, for belts at any pose), auto (plane for a belt with path.angle or path.pose).",
    )
    tpose_step: Annotated[Num, Field(ge=0.02, le=0.5)] = Field(0.1, description="Grid spacing of the t_pose plane (m).")
    compute_time: Literal["model", "measured"] = Field(
        "model", description="Charge compute to the sim clock by a fixed model (deterministic) or by wall time."
    )
    ik_call_s: Annotated[Num, Field(ge=0, le=1)] = Field(
        IK_CALL_S,
        description="Sim time charged per IK solve (each verified by forward kinematics) under compute_time: model "
        "(s); the default is the median measured on the reference machine, rounded up.",
    )
    plan_call_s: Annotated[Num, Field(ge=0, le=1)] = Field(
        0.005, description="Sim time charged per planning pass (fit + timeline) under compute_time: model (s)."
    )
    jacobian_call_s: Annotated[Num, Field(ge=0, le=1)] = Field(
        0.0002, description="Sim time charged per Jacobian evaluation under compute_time: model (s)."
    )
    otg_call_s: Annotated[Num, Field(ge=0, le=1)] = Field(
        0.0002, description="Sim time charged per online trajectory generation (ruckig) under compute_time: model (s)."
    )
    margin: Annotated[Num, Field(ge=0, le=5)] = Field(
        0.05, description="Slack required between the arm's arrival and the object's (s)."
    )
    max_replans: Annotated[Int, Field(ge=0, le=20)] = Field(
        3,
        description="Re-plans allowed after commitment when the prediction moves beyond the gripper's tolerance "
        "(the object would come before the gripper is down, or pass beside it); 0: never, as in the paper.",
    )
    provisional: Annotated[bool, Strict()] = Field(
        True,
        description="Intercept with predictor.omega: auto: plan once the fit has settled on the latest ω estimate, "
        "before it is stable, and follow its changes while waiting (false: wait for a stable ω).",
    )
    refine_arrival: Annotated[bool, Strict()] = Field(
        True,
        description="Keep observing during the approach and re-time the close to the latest predicted arrival "
        "(false: close at the planned time, as in the paper).",
    )


class TrackSpec(Section):
    rate_hz: Annotated[Num, Field(ge=10, le=240)] = Field(
        60.0, description="Control ticks per second: each re-plans the arm's online trajectory (Hz)."
    )
    gain: Annotated[Num, Field(gt=0, le=100)] = Field(
        10.0,
        description="While tracking, the grasp frame moves at the object's predicted velocity plus this times its "
        "distance from the object (1/s).",
    )
    approach_height: Annotated[Num, Field(ge=0.02, le=0.3)] = Field(
        0.08, description="The arm meets the object this far above the grasp height, then descends with it (m)."
    )
    descend_speed: Annotated[Num, Field(gt=0, le=2)] = Field(
        0.4, description="Descent speed of the grasp frame while tracking (m/s)."
    )
    close_above: Annotated[Num, Field(ge=0, le=0.1)] = Field(
        0.02, description="Start closing the fingers when the grasp frame is this far above the grasp height (m)."
    )
    lift_speed: Annotated[Num, Field(gt=0, le=2)] = Field(0.5, description="Lift speed after the grasp (m/s).")
    brake: Annotated[Num, Field(gt=0, le=20)] = Field(
        3.0,
        description="After the grasp, the hand brakes to rest at this rate, or the robot's reference if lower (m/s²).",
    )
    meet_step: Annotated[Num, Field(ge=0.01, le=1)] = Field(
        0.05, description="Spacing of the candidate meeting times tried when planning the approach (s)."
    )
    meet_horizon: Annotated[Num, Field(gt=0, le=10)] | None = Field(
        None,
        description="The latest meeting time tried, after the decision (s); null: the robot's (the Panda 2, the "
        "Fetch 3: its approaches take up to 2.2 s).",
    )
    replan_tol: Annotated[Num, Field(gt=0, le=0.1)] = Field(
        0.005, description="A re-plan is counted when the meeting point moves more than this between ticks (m)."
    )
    meet_slack: Annotated[Num, Field(ge=0, le=2)] = Field(
        0.3,
        description="A meeting time is taken only if the arm's fastest approach needs at most 1/(1 + this) of the "
        "time left: the slack lets the approach follow a changing prediction.",
    )
    on_tol: Annotated[Num, Field(gt=0, le=0.05)] = Field(
        0.004, description="The descent starts once the grasp frame is this close to the object, sideways (m)."
    )
    close_tol: Annotated[Num, Field(gt=0, le=0.05)] = Field(
        0.005, description="The fingers close only while the grasp frame is this close to the object, sideways (m)."
    )
    yaw_tol: Annotated[Num, Field(gt=0, le=45)] = Field(
        8.0,
        description="... and while the fingers are this well aligned with the object's faces, by the heading of its "
        "predicted motion (degrees).",
    )
    predictor: Literal["local", "path"] = Field(
        "local",
        description="local: a short-memory polynomial fit of the last observations, which knows no path shape; "
        "path: the predictor section's model. Either converges on the settings below.",
    )
    local_degree: Annotated[Int, Field(ge=1, le=3)] = Field(2, description="Polynomial degree of the local fit.")
    local_memory_s: Annotated[Num, Field(gt=0, le=10)] = Field(
        0.4, description="Memory of the local fit: λ = exp(−1 / (observer.rate_hz · local_memory_s)) (s)."
    )
    converge_std: Annotated[Num, Field(gt=0, le=0.1)] = Field(
        0.01, description="The prediction has converged when its standard error over converge_horizon is below (m)."
    )
    converge_horizon: Annotated[Num, Field(gt=0, le=5)] = Field(
        0.3, description="Convergence is judged this far ahead: about the approach's length (s)."
    )


class ControllerSpec(Section):
    type: Annotated[str, Strict()] = Field(
        "intercept",
        description="Which controller grasps: intercept (the paper's: wait at the predicted intercept and close "
        "as the object arrives), track (meet the object and grasp while moving with it), a name an installed package "
        'registers (entry points dgrasp.controllers), or a Controller subclass by its import path "module:Class".',
        json_schema_extra={"registry": "controller"},
    )
    track: TrackSpec = TrackSpec()

    @field_validator("type")
    @classmethod
    def _known(cls, value: str) -> str:
        return registry.check("controller", value, "controller.type")  # controllers checks what a class is
