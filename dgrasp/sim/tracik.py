"""TRAC-IK (Beeson & Ames, Humanoids 2015) behind the IKSolver interface, through the optional `pytracik` package.

The paper's Fetch used MoveIt with TRAC-IK. `TracIKSolver` answers `solve()` like `IKSolver` does, and checks every
answer the same way: forward kinematics of the same URDF on its own PyBullet kinematic client, the same position and
angle tolerance, the same joint limits. Only the solver in between differs.

TRAC-IK runs two solvers concurrently (KDL's Newton iteration with random restarts and an SQP) and returns the first
answer; which one wins depends on thread timing, so unlike PyBullet's IK it is not bit-for-bit deterministic.
"""

from __future__ import annotations

import numpy as np

from dgrasp.planning.plans import IKResult
from dgrasp.sim import console_to_log
from dgrasp.sim.ik import IKSolver, quaternion_angle
from dgrasp.sim.robots import RobotModel, down_quaternion

MISSING = 'planner.ik_solver: trac_ik needs the optional extra: pip install -e ".[tracik]"'
DEFAULT_TIMEOUT = 0.005  # s per TRAC-IK call when no timeout is given (TRAC-IK's own default)
EPSILON = 1e-5  # TRAC-IK's convergence threshold on the pose error (m, rad); tighter than the FK check
SOLVE_TYPES = ("Speed", "Distance", "Manip1", "Manip2")


class TracIKUnavailable(ImportError):
    """`planner.ik_solver: trac_ik` was asked for, but the pytracik package is not installed (or does not load)."""

    def __init__(self, detail: str = ""):
        super().__init__(MISSING + (f" ({detail})" if detail else ""))


def _pytracik():
    try:
        import pytracik
    except ImportError as exc:  # not installed, or its bundled libraries do not load
        raise TracIKUnavailable(str(exc)) from None
    return pytracik


def available() -> bool:
    """Whether TRAC-IK can be used here."""
    try:
        _pytracik()
    except TracIKUnavailable:
        return False
    return True


class TracIKSolver(IKSolver):
    """Inverse kinematics by TRAC-IK on the chain from the URDF's root link to the grasp frame.

    Parameters
    ----------
    model : RobotModel
        The robot; its URDF is parsed once for the chain root → `model.ee_link`.
    tol, angle_tol : float
        Forward-kinematics tolerance of an answer (m, rad), as for IKSolver.
    solve_type : str
        TRAC-IK's mode: "Speed" (first answer, the default of MoveIt's TRAC-IK plugin), "Distance" (nearest the seed
        within the timeout; uses all of it), "Manip1", "Manip2".

    `solve(..., timeout=m)` gives TRAC-IK at most m seconds in all (m / 2 per yaw when both yaws are tried);
    without a timeout each call gets TRAC-IK's default 5 ms. `max_iterations` is accepted for the IKSolver
    interface and unused: TRAC-IK restarts internally until it succeeds or runs out of time.
    """

    def __init__(self, model: RobotModel, tol: float = 1e-4, angle_tol: float = 1e-3, solve_type: str = "Speed"):
        self._tracik = _pytracik()
        if solve_type not in SOLVE_TYPES:
            raise ValueError(f"solve_type: must be one of {', '.join(SOLVE_TYPES)}, got {solve_type!r}")
        super().__init__(model, tol, angle_tol)
        self.solve_type = solve_type
        self.root = self.client.getBodyInfo(self.body)[0].decode()
        with open(model.urdf_path) as f:
            self.urdf = f.read()
        # The chain's root frame is the URDF root at base_xyz, unrotated (load_robot): targets are shifted into it.
        self.base = np.asarray(model.base_xyz, dtype=float)
        self._solvers: dict[float, object] = {}
        try:
            self._solver(DEFAULT_TIMEOUT)  # parse now: a bad URDF or chain fails here, not in the first solve
        except BaseException:
            super().close()
            raise

    def _solver(self, timeout: float):
        """The TRAC-IK instance for one per-call timeout (TRAC-IK fixes the timeout at construction)."""
        key = round(float(timeout), 6)
        solver = self._solvers.get(key)
        if solver is None:
            t = self._tracik
            with console_to_log():  # KDL warns on stderr about the root link's inertia
                solver = t.TRAC_IK(
                    self.root, self.model.ee_link, self.urdf, key, EPSILON, getattr(t.SolveType, self.solve_type)
                )
            n = t.get_num_joints(solver)
            if n != self.model.dof:
                raise ValueError(
                    f"TRAC-IK chain {self.root} → {self.model.ee_link} has {n} joints, the model {self.model.dof}"
                )
            # The same limits as PyBullet's (and the FK check's); this also sidesteps pytracik reading the limits of
            # joints with a <safety_controller> as [0, 0].
            t.set_joint_limits(solver, self.arm_lower.tolist(), self.arm_upper.tolist())
            self._solvers[key] = solver
        return solver

    def close(self) -> None:
        self._solvers.clear()
        super().close()

    def _solve_one(self, position, yaw, seed, max_iterations, start, timeout, tries) -> IKResult:
        """One yaw's TRAC-IK call, with an equal share of `timeout` (TRAC-IK's own default when None)."""
        budget = (DEFAULT_TIMEOUT if timeout is None else float(timeout)) / tries
        target = np.asarray(position, dtype=float)
        quat = down_quaternion(yaw)
        x, y, z = (target - self.base).tolist()
        answer = self._tracik.ik(self._solver(max(budget, 1e-4)), seed, x, y, z, *quat)
        found = answer[0] >= 0
        q = np.asarray(answer[1:], dtype=float) if found else seed.copy()  # a miss returns uninitialised joints
        pos, orn = self.forward(q)
        pos_err = float(np.linalg.norm(pos - target))
        ang_err = quaternion_angle(orn, quat)
        within = bool(np.all(q >= self.arm_lower) and np.all(q <= self.arm_upper))
        success = bool(found and within and pos_err < self.tol and ang_err < self.angle_tol)
        return IKResult(q, pos_err, ang_err, success, 1, 0.0, yaw)


def make_ik_solver(kind: str, model: RobotModel, tol: float = 1e-4) -> IKSolver:
    """The IK solver a spec's `planner.ik_solver` names: "pybullet" (IKSolver) or "trac_ik" (TracIKSolver)."""
    if kind == "pybullet":
        return IKSolver(model, tol=tol)
    if kind == "trac_ik":
        return TracIKSolver(model, tol=tol)
    raise ValueError(f"planner.ik_solver: must be pybullet or trac_ik, got {kind!r}")
