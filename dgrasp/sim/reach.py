"""Whether a spec's path ever comes within the arm's reach: checked before any trial runs."""

from __future__ import annotations

import contextlib
from collections.abc import Sequence

import numpy as np

from dgrasp.motion import paths
from dgrasp.planning.plans import PREGRASP_YAW, grasp_height
from dgrasp.sim.robots import robot_model
from dgrasp.sim.tracik import make_ik_solver
from dgrasp.spec import ExperimentSpec
from dgrasp.spec.path_section import ROBOT_BASE_XY

SAMPLE_DT = 0.1  # s between path samples


class _Arms:
    """The kinematic model and IK solver of each distinct arm (robot, torso height, solver, tolerance) a series of
    checks needs, built once and closed together."""

    def __init__(self) -> None:
        self._made: dict = {}
        self._stack = contextlib.ExitStack()

    def __enter__(self) -> _Arms:
        return self

    def __exit__(self, *exc) -> None:
        self._stack.close()

    def of(self, spec: ExperimentSpec):
        key = (spec.robot, spec.arm.torso_height, spec.planner.ik_solver, spec.arm.ik_tol)
        if key not in self._made:
            model = robot_model(spec.robot, spec.arm.torso_height)
            ik = make_ik_solver(spec.planner.ik_solver, model, tol=spec.arm.ik_tol)
            self._stack.callback(ik.close)
            self._made[key] = (model, ik)
        return self._made[key]


def pregrasp_problem(spec: ExperimentSpec, arms: _Arms | None = None) -> str:
    """Why the arm cannot take its pre-grasp pose (the grasp frame arm.hover above arm.pregrasp, pointing down, as
    dgrasp.sim.kinematics.pregrasp_joints solves it), or "" when it can."""
    with contextlib.ExitStack() as stack:
        arms = arms or stack.enter_context(_Arms())
        model, ik = arms.of(spec)
        (px, py), hover = spec.arm.pregrasp, spec.arm.hover
        answer = ik.solve((px, py, hover), PREGRASP_YAW, np.asarray(model.ready))
    if answer.success:
        return ""
    return (
        f"the pre-grasp pose ({px:g}, {py:g}) at hover {hover:g} m is out of the {spec.robot}'s reach (IK misses it "
        f"by {answer.position_error * 1000:.0f} mm); every trial and the t_pose table start from it"
    )


def path_reach(spec: ExperimentSpec) -> tuple[bool, str]:
    """(True, "") if the arm can take its pre-grasp pose and some point of the path within the planning horizon
    can be grasped; else (False, why)."""
    return path_reaches([spec])[0]


def path_reaches(specs: Sequence[ExperimentSpec]) -> list[tuple[bool, str]]:
    """path_reach of each spec, with one model and IK solver per distinct arm among them."""
    with _Arms() as arms:
        return [_path_reach(spec, arms) for spec in specs]


def _path_reach(spec: ExperimentSpec, arms: _Arms) -> tuple[bool, str]:
    pregrasp = pregrasp_problem(spec, arms)
    if pregrasp:
        return False, f"arm.pregrasp: {pregrasp}"
    path = paths.from_spec(spec.path, base=ROBOT_BASE_XY[spec.robot])  # a posed belt at its range's midpoint
    ts = np.arange(0.0, spec.planner.horizon + SAMPLE_DT / 2, SAMPLE_DT)
    points = path.position(ts)
    headings = path.heading(ts)
    (x0, x1), (y0, y1) = spec.scene.table_x, spec.scene.table_y
    model, ik = arms.of(spec)
    seed = np.asarray(model.ready)
    z_grasp = grasp_height(spec)
    on_table = (points[:, 0] > x0) & (points[:, 0] < x1) & (points[:, 1] > y0) & (points[:, 1] < y1)
    for (x, y), heading in zip(points[on_table], headings[on_table], strict=True):
        low = ik.solve((x, y, z_grasp), heading, seed)
        if low.success and ik.solve((x, y, spec.arm.hover), heading, low.q).success:
            return True, ""
    if not on_table.any():
        return False, "the path leaves the table before the first observation"
    return False, (
        f"the path never comes within the {spec.robot}'s reach within the planning horizon "
        f"({spec.planner.horizon} s): no point of it can be grasped from hover {spec.arm.hover} m"
    )
