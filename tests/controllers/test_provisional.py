"""When the intercept controller may plan: on a converged prediction, or on a provisional one (an auto ω not yet
stable) only when the object would otherwise leave reach (pure, on a stand-in predictor)."""

import numpy as np

from dgrasp.controllers.provisional import PROVISIONAL_HORIZON, ConvergenceGate


class Belt:
    """A predictor stand-in: the object at y = 0.6 − speed·t (m); converged only provisionally until `stable_at`."""

    def __init__(self, speed: float, stable_at: float = np.inf):
        self.speed, self.stable_at, self.n, self.last_t = speed, stable_at, 0, 0.0

    def see(self, t: float) -> None:
        self.n, self.last_t = self.n + 1, t

    def converged(self, provisional: bool = False) -> bool:
        return provisional or self.last_t >= self.stable_at

    def predict(self, ts):
        ts = np.asarray(ts, dtype=float)
        return np.stack([np.full(ts.shape, 0.6), 0.6 - self.speed * ts], axis=-1)


def within(y0: float, y1: float):
    return lambda points, ts: (points[:, 1] > y0) & (points[:, 1] < y1)


def test_a_provisional_prediction_is_acted_on_only_once_the_object_would_leave_reach():
    slow, fast = Belt(0.05), Belt(0.3)
    for belt in (slow, fast):
        belt.see(1.0)
    reach = within(-0.4, 0.4)
    assert not ConvergenceGate(slow, reach).ready()  # in reach for 16 s more: wait for a stable ω
    gate = ConvergenceGate(fast, reach)
    assert gate.ready() and gate.provisional  # out of reach 3 s from now (y < -0.4 at t = 3.33 s)
    assert not ConvergenceGate(fast, reach, allow=False).ready()
    assert not ConvergenceGate(fast, within(-2.0, 2.0)).ready()  # still in reach at the horizon's end
    assert PROVISIONAL_HORIZON > (0.6 + 0.4) / 0.3 - 1.0


def test_a_stable_prediction_is_acted_on_at_once_and_is_not_provisional():
    belt = Belt(0.05, stable_at=1.0)
    belt.see(1.0)
    gate = ConvergenceGate(belt, within(-0.4, 0.4), allow=False)
    assert gate.ready() and not gate.provisional
