"""Compute charged to the sim clock: the world keeps moving while the robot thinks (pure python).

The robot's planning thread runs one thing at a time: planning passes (fit + timeline) and IK solves, each
verified by forward kinematics. Every one of them made while the world runs is charged, in one of two modes:

- ``model``: a fixed cost per solve (`ik_call_s`) and per planning pass (`plan_call_s`); deterministic.
- ``measured``: the wall time each one actually took, summed (they run one after another).

Perception runs on its own thread: a camera frame delays its observation by its cost, see dgrasp.trial.observers.
"""

from __future__ import annotations

from dataclasses import dataclass

MODES = ("model", "measured")


@dataclass(frozen=True)
class ComputeModel:
    """How compute is charged (s of sim time). `solves_per_candidate` sizes the planner's pre-filter."""

    mode: str
    plan_call_s: float
    ik_call_s: float
    solves_per_candidate: int = 1
    jacobian_call_s: float = 0.0
    otg_call_s: float = 0.0

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        if self.plan_call_s < 0 or self.ik_call_s < 0 or self.solves_per_candidate < 1:
            raise ValueError("plan_call_s and ik_call_s must be >= 0 and solves_per_candidate >= 1")

    def solve_cost(self, wall_s: float) -> float:
        """Sim time charged for one IK solve that took `wall_s` (s)."""
        return self.ik_call_s if self.mode == "model" else float(wall_s)

    def pass_cost(self, wall_s: float) -> float:
        """Sim time charged for one planning pass that took `wall_s` (s) outside its IK solves."""
        return self.plan_call_s if self.mode == "model" else float(wall_s)

    def cost(self, fixed_s: float, wall_s: float) -> float:
        """Sim time charged for a call whose model cost is `fixed_s` and which took `wall_s` (s)."""
        return fixed_s if self.mode == "model" else float(wall_s)

    def expected(self, candidates: int) -> float:
        """The modelled charge of a pass that tries `candidates` candidates (s): the planner's pre-filter."""
        return self.plan_call_s + self.ik_call_s * self.solves_per_candidate * candidates


class ComputeLedger:
    """Every charge of one trial: counts, the sim time charged and the wall time really spent.

    `charged_s` only grows; callers take differences around a piece of work to know what it cost.
    """

    def __init__(self, model: ComputeModel):
        self.model = model
        self.solves = 0
        self.passes = 0
        self.jacobians = 0
        self.otgs = 0
        self.servo_steps = 0
        self.servo_s = 0.0  # charged to the arm's own control loop, not the planning thread
        self.timeouts = 0
        self.charged_s = 0.0
        self.solve_wall_s = 0.0
        self.pass_wall_s = 0.0

    def charge_solve(self, wall_s: float) -> float:
        """Charge one IK solve; returns its cost (s)."""
        cost = self.model.solve_cost(wall_s)
        self.solves += 1
        self.solve_wall_s += wall_s
        self.charged_s += cost
        return cost

    def charge_pass(self, wall_s: float) -> float:
        """Charge one planning pass (fit + timeline, without its IK); returns its cost (s)."""
        cost = self.model.pass_cost(wall_s)
        self.passes += 1
        self.pass_wall_s += wall_s
        self.charged_s += cost
        return cost

    def charge_jacobian(self, wall_s: float) -> float:
        """Charge one Jacobian evaluation (a servo's differential kinematics); returns its cost (s)."""
        return self._charge("jacobians", self.model.jacobian_call_s, wall_s)

    def charge_otg(self, wall_s: float) -> float:
        """Charge one online trajectory generation (ruckig); returns its cost (s)."""
        return self._charge("otgs", self.model.otg_call_s, wall_s)

    def charge_servo(self, wall_s: float) -> float:
        """Charge one step of the Cartesian velocity layer (a Jacobian and forward kinematics). It runs in the
        arm's control loop within the physics step, so it is accounted apart and keeps no thread busy."""
        cost = self.model.cost(2 * self.model.jacobian_call_s, wall_s)
        self.servo_steps += 1
        self.servo_s += cost
        return cost

    def _charge(self, counter: str, fixed_s: float, wall_s: float) -> float:
        cost = self.model.cost(fixed_s, wall_s)
        setattr(self, counter, getattr(self, counter) + 1)
        self.pass_wall_s += wall_s
        self.charged_s += cost
        return cost

    def charge_think(self, seconds: float) -> float:
        """Charge compute the controller reports itself (a Think command: a policy's inference, say)."""
        if not seconds >= 0:
            raise ValueError(f"Think: seconds must be >= 0, got {seconds!r}")
        self.charged_s += float(seconds)
        return float(seconds)

    def charge_timeout(self, extra_s: float) -> float:
        """A candidate that ran out of its IK budget is charged up to the budget: the solver ran until then."""
        self.timeouts += 1
        self.charged_s += max(0.0, extra_s)
        return max(0.0, extra_s)

    @property
    def wall_s(self) -> float:
        """Wall time really spent on what was charged (s)."""
        return self.solve_wall_s + self.pass_wall_s


class Budget:
    """The IK time budget of one candidate (planner.ik_timeout), in charged seconds of either mode."""

    def __init__(self, ledger: ComputeLedger, limit_s: float | None):
        self.ledger, self.limit_s = ledger, limit_s
        self.start = ledger.charged_s
        self.exhausted = False

    @property
    def spent_s(self) -> float:
        return self.ledger.charged_s - self.start

    def allows_another(self) -> bool:
        """Whether one more solve fits: in model mode its cost is known, in measured mode time must be left."""
        if self.limit_s is None:
            return True
        if self.ledger.model.mode == "model":
            return self.spent_s + self.ledger.model.ik_call_s <= self.limit_s + 1e-12
        return self.spent_s < self.limit_s

    def remaining_s(self) -> float | None:
        return None if self.limit_s is None else max(0.0, self.limit_s - self.spent_s)

    def time_out(self) -> None:
        """Give up: the candidate is charged up to its limit, once."""
        if not self.exhausted and self.limit_s is not None:
            self.ledger.charge_timeout(self.limit_s - self.spent_s)
        self.exhausted = True
