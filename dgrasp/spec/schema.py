"""The experiment schema: every section of a spec, strict (unknown keys are errors), with units in each field's doc.

Frames and units: the table frame has its origin on the table top under the robot base, x away from the robot,
z up; lengths in metres, times in seconds, masses in kilograms, forces in newtons, angles in degrees where a
person writes them (`start_angle`) and radians per second for angular rates (`omega`).
"""

from __future__ import annotations

import reprlib
from typing import Annotated, Any, Literal

from pydantic import Field, Strict, field_validator, model_validator

from dgrasp import registry
from dgrasp.spec.base_section import BaseSpec, base_problem
from dgrasp.spec.controller_section import ControllerSpec, PlannerSpec
from dgrasp.spec.object_section import ObjectSpec
from dgrasp.spec.path_section import ROBOT_BASE_XY, LinearPathSpec, PathSpec, path_extent
from dgrasp.spec.profile_section import unresolved_profile
from dgrasp.spec.types import Int, Num, Pair, Point, Section

Degree = Annotated[Int, Field(ge=0, le=4)]
PROFILE_CHANGE_KEYS = {"step": "at", "ramp": "at", "stop_and_go": "run_s", "segments": "length", "random": "rate"}
MAX_TABLE_M = 5.0  # m: the table's extent from the robot's side of it, either way


class SimSpec(Section):
    rate_hz: Annotated[Num, Field(ge=60, le=2000)] = Field(240.0, description="Physics step rate (Hz).")
    max_sim_s: Annotated[Num, Field(gt=0, le=600)] = Field(
        40.0, description="Sim-time budget of one trial (s); a trial that runs longer ends as `timeout`."
    )


class SceneSpec(Section):
    table_x: Pair = Field((-0.3, 1.0), description="Table extent along x in the table frame (m).")
    table_y: Pair = Field((-0.8, 0.8), description="Table extent along y in the table frame (m).")
    belt_height: Annotated[Num, Field(gt=0, le=0.3)] = Field(
        0.04, description="Height of the belt (or carrier) top surface above the table (m)."
    )
    belt_width: Annotated[Num, Field(gt=0, le=1.0)] = Field(0.2, description="Width of the linear belt (m).")

    @model_validator(mode="after")
    def _ordered(self) -> SceneSpec:
        for name in ("table_x", "table_y"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"{name} must be [low, high] with low < high, got [{lo}, {hi}]")
            if max(abs(lo), abs(hi)) > MAX_TABLE_M:
                raise ValueError(f"scene.{name}: [{lo:g}, {hi:g}] m; the table lies within ±{MAX_TABLE_M:g} m")
        return self


class ArmSpec(Section):
    pregrasp: Pair = Field((0.6, 0.0), description="(x, y) of the pre-grasp pose in the table frame (m).")
    hover: Annotated[Num, Field(gt=0.05, le=0.8)] = Field(
        0.5, description="Pre-grasp height of the grasp point above the table (m); the paper's 0.5 m."
    )
    lift_height: Annotated[Num, Field(gt=0.02, le=0.5)] = Field(0.15, description="Lift after grasping (m).")
    ik_tol: Annotated[Num, Field(gt=0, le=0.01)] = Field(
        1e-4, description="IK answers whose forward-kinematics error exceeds this are unreachable (m)."
    )
    velocity_scale: Annotated[Num, Field(ge=0.01, le=1)] = Field(
        1.0, description="Fraction of the robot's joint velocity limits used by trajectories."
    )
    acceleration_scale: Annotated[Num, Field(ge=0.01, le=1)] = Field(
        1.0, description="Fraction of the robot's joint acceleration limits used by trajectories."
    )
    torso_height: Annotated[Num, Field(ge=0, le=0.38615)] = Field(
        0.0, description="Fixed torso lift of the Fetch (m); ignored by the Panda."
    )


class ObserverSpec(Section):
    type: Literal["ground_truth", "camera"] = Field("ground_truth", description="How the object is seen.")
    rate_hz: Annotated[Num, Field(gt=0, le=240)] = Field(30.0, description="Observation rate (Hz).")
    noise_std: Annotated[Num, Field(ge=0, le=0.05)] = Field(
        0.0, description="Gaussian noise on each observed coordinate (m, standard deviation)."
    )
    camera: Literal["side", "head"] = Field("side", description="Camera preset of observer.type camera.")
    eye: Point | None = Field(None, description="Camera position (m); null: the preset's.")
    target: Point | None = Field(None, description="Point the camera looks at (m); null: the preset's.")
    fov: Annotated[Num, Field(gt=5, lt=150)] = Field(60.0, description="Camera vertical field of view (degrees).")
    width: Annotated[Int, Field(ge=32, le=1920)] = Field(320, description="Camera image width (px).")
    height: Annotated[Int, Field(ge=24, le=1080)] = Field(240, description="Camera image height (px).")
    frame_s: Annotated[Num, Field(ge=0, le=1)] = Field(
        0.03, description="Sim time charged per camera frame under planner.compute_time: model (s)."
    )

    @model_validator(mode="after")
    def _looks_somewhere(self) -> ObserverSpec:
        if self.eye is not None and self.eye == self.target:
            raise ValueError(f"observer.eye: equals observer.target {list(self.target)}; the camera would see nothing")
        return self


class PredictorSpec(Section):
    degree: Degree | tuple[Degree, Degree] = Field(
        1, description="Polynomial degree of the RLS features (0–4): one for both axes, or [degree_x, degree_y]."
    )
    omega: Annotated[Num, Field(ge=0, le=50)] | Literal["auto", "path"] = Field(
        "auto",
        description="Angular frequency of the cos/sin features (rad/s); 0 drops them; auto estimates it.",
    )
    oscillation: Literal["both", "x", "y", "circle"] = Field(
        "both",
        description="Where the cos/sin pair goes: both axes (the paper's), x or y only, or one rotating pair "
        "shared by x and y (a circle).",
    )
    lam: Annotated[Num, Field(gt=0, le=1)] | None = Field(
        None, description="RLS forgetting factor λ, 0 < λ ≤ 1; null: 1 (no forgetting), or from memory_s."
    )
    memory_s: Annotated[Num, Field(gt=0, le=600)] | None = Field(
        None,
        description="The fit's memory instead of lam (s): λ = exp(−1/(observer.rate_hz · memory_s)), the same "
        "memory at any observation rate; giving both is an error.",
    )
    detector: Annotated[str, Strict()] = Field(
        "off",
        description="Change detection on the fit's innovations: off, or cusum (a CUSUM of the normalised "
        "innovations; on an alarm the fit restarts from the estimated onset of the change).",
        json_schema_extra={"registry": "detector"},
    )
    detect_threshold: Annotated[Num, Field(gt=0, le=1000)] = Field(
        35.0,
        description="Alarm threshold h of the detector's statistic (normalised innovation units); 35: no false "
        "alarm in 3000 s of simulated 2 mm, 60 Hz observation, a ±0.2 m/s step found within 0.09 s.",
    )
    detect_drift: Annotated[Num, Field(ge=0, le=100)] = Field(
        2.0, description="Allowance k subtracted from each normalised innovation beyond its mean (2 for x and y)."
    )
    delta: Annotated[Num, Field(ge=1e-6, le=1e12)] = Field(  # P − KφᵀP cancels δ-sized numbers; φᵀPφ overflows
        1e8, description="Initial covariance P(0) = δ·I (above 1e12 the fit loses digits; below 1e-6 θ is pinned)."
    )
    converge_tol: Annotated[Num, Field(gt=0, le=0.1)] = Field(
        0.002, description="Converged when the predicted path moves less than this between updates (m)."
    )
    min_observations: Annotated[Int, Field(ge=3, le=1000)] = Field(
        10, description="Observations before convergence may be declared."
    )
    horizon: Annotated[Num, Field(gt=0, le=30)] = Field(
        1.5, description="Convergence is judged on the prediction from now to this far ahead (s)."
    )
    converge_std: Annotated[Num, Field(gt=0, le=0.1)] | None = Field(
        0.003,
        description="Converged also needs the prediction's standard error (from the fit's covariance and residuals) "
        "below this over the horizon (m); null: the paper's test alone.",
    )

    @field_validator("degree", mode="before")
    @classmethod
    def _degree(cls, value: Any) -> int | tuple[int, int]:
        def ok(v: Any) -> bool:
            return isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 4

        if ok(value):
            return value
        if isinstance(value, list | tuple) and len(value) == 2 and all(ok(v) for v in value):
            return (value[0], value[1])
        shown = reprlib.repr(value)  # short even for an alias bomb
        raise ValueError(f"predictor.degree: must be an integer 0–4 or a pair [degree_x, degree_y], got {shown}")

    @field_validator("detector")
    @classmethod
    def _known_detector(cls, value: str) -> str:
        return registry.check("detector", value, "predictor.detector")

    @model_validator(mode="after")
    def _one_memory(self) -> PredictorSpec:
        if self.lam is not None and self.memory_s is not None:
            raise ValueError("predictor.memory_s: give predictor.lam or predictor.memory_s, not both")
        return self


class GripperSpec(Section):
    max_opening: Annotated[Num, Field(gt=0, le=0.2)] = Field(0.08, description="Finger opening when open (m).")
    velocity: Annotated[Num, Field(ge=0.005, le=1)] = Field(
        0.1, description="Closing speed of the opening (m/s); t_gripper = (max_opening − size)/velocity."
    )
    force: Annotated[Num, Field(gt=0, le=200)] = Field(30.0, description="Force per finger (N).")


class EvaluateSpec(Section):
    trials: Annotated[Int, Field(ge=1, le=100000)] = Field(25, description="Trials per evaluation.")
    start_jitter: Annotated[Num, Field(ge=0, le=0.2)] = Field(
        0.02, description="Uniform jitter of the start along the path, ± this (m)."
    )


class ExperimentSpec(Section):
    name: Annotated[str, Strict(), Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", max_length=80)] = Field(
        "experiment", description="Name of the study; the default run folder is results/<name>/<command>/."
    )
    seed: Annotated[Int, Field(ge=0, lt=2**32)] = Field(0, description="Base seed; trial i uses (seed, i).")
    robot: Literal["panda", "fetch"] = Field("panda", description="Robot model.")
    sim: SimSpec = SimSpec()
    scene: SceneSpec = SceneSpec()
    arm: ArmSpec = ArmSpec()
    object: ObjectSpec = ObjectSpec()
    path: PathSpec = LinearPathSpec()
    observer: ObserverSpec = ObserverSpec()
    predictor: PredictorSpec = PredictorSpec()
    planner: PlannerSpec = PlannerSpec()
    controller: ControllerSpec = ControllerSpec()
    gripper: GripperSpec = GripperSpec()
    evaluate: EvaluateSpec = EvaluateSpec()
    base: BaseSpec = BaseSpec()

    @model_validator(mode="before")
    @classmethod
    def _linear_by_default(cls, data: Any) -> Any:
        if isinstance(data, dict) and isinstance(data.get("path"), dict) and "type" not in data["path"]:
            data = {**data, "path": {"type": "linear", **data["path"]}}
        return data

    @model_validator(mode="after")
    def _consistent(self) -> ExperimentSpec:
        if self.observer.rate_hz > self.sim.rate_hz:
            raise ValueError(
                f"observer.rate_hz: {self.observer.rate_hz:g} Hz is above sim.rate_hz = {self.sim.rate_hz:g} Hz "
                "(the object is observed at physics steps)"
            )
        if self.object.shape == "cube" and self.gripper.max_opening <= self.object.size:
            raise ValueError(f"gripper.max_opening: must exceed object.size = {self.object.size} m")
        limits = {"x": self.scene.table_x, "y": self.scene.table_y}
        for key, axis, (a, b) in path_extent(self.path, self.object.footprint, ROBOT_BASE_XY[self.robot]):
            lo, hi = limits[axis]
            if a < lo or b > hi:
                raise ValueError(
                    f"{key}: the path spans {axis} in [{a:.3f}, {b:.3f}] m, outside the table "
                    f"scene.table_{axis} = [{lo}, {hi}]"
                )
        px, py = self.arm.pregrasp
        if not (limits["x"][0] <= px <= limits["x"][1] and limits["y"][0] <= py <= limits["y"][1]):
            raise ValueError("arm.pregrasp: must lie over the table")
        self._change_in_budget()
        problem = unresolved_profile(self.path.profile, self.sim.rate_hz) or base_problem(self)
        if problem is not None:
            raise ValueError(problem)
        turned = getattr(self.path, "turned", False)
        plane = self.planner.tpose_grid == "plane" or (self.planner.tpose_grid == "auto" and turned)
        if plane and self.planner.tpose_table != "auto":
            raise ValueError(
                "planner.tpose_table: a t_pose file is a table along the pre-grasp line; the plane a belt at any pose "
                "needs (planner.tpose_grid) is built and cached automatically: use auto"
            )
        return self

    def _change_in_budget(self) -> None:
        """A profile whose first change could come only after the trial's sim-time budget is an error."""
        profile = self.path.profile
        bound = profile.first_change_bound(self.path.speed)
        if bound is not None and bound >= self.sim.max_sim_s:
            key = PROFILE_CHANGE_KEYS[profile.type]
            raise ValueError(
                f"path.profile.{key}: the first change would come at {bound:g} s, after sim.max_sim_s = "
                f"{self.sim.max_sim_s:g} s"
            )
