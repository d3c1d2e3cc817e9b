"""When the intercept controller may act on its prediction (pure): once it has converged, or, with an auto ω not
yet stable, once the fit has settled on the latest estimate and the object would otherwise get away.

Over a short arc a sinusoid's frequency is barely identifiable (dgrasp/predict/omega.py): at 0.3 m/s on
experiments/sinusoidal.yaml the estimate is stable only after the object has left the arm's reach. A plan on the
provisional estimate, with time to spare at the waiting point (PROVISIONAL_MARGIN) and the waiting hand following
the crossing as the estimate settles (dgrasp/controllers/refine.py), catches it; where there is time to wait for a
stable ω (the object stays in reach beyond PROVISIONAL_HORIZON), the controller waits.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

PROVISIONAL_MARGIN = 0.5  # s: the extra time a provisional plan leaves the waiting hand to follow its changes
PROVISIONAL_HORIZON = 3.0  # s: a provisional prediction is acted on once the object would leave reach within this
STEP = 0.05  # s between the times the object's passage out of reach is looked for


class ConvergenceGate:
    """`ready()`: whether the controller may plan now; `provisional`: whether that rests on a provisional
    prediction. Tested once per observation (the test costs more than a physics step). `reachable(points, ts)`
    says which predicted points (N × 2, at times ts) the arm can grasp; `allow` False waits for a stable ω."""

    def __init__(self, predictor, reachable: Callable[[np.ndarray, np.ndarray], np.ndarray], allow: bool = True):
        self.predictor, self.reachable, self.allow = predictor, reachable, allow
        self._at = (-1, False, False)  # (predictor.n, ready, converged) of the last test

    def ready(self) -> bool:
        p = self.predictor
        if self._at[0] != p.n:
            stable = p.converged()
            provisional = not stable and self.allow and p.converged(provisional=True)
            self._at = (p.n, stable or (provisional and self._leaving(p.last_t)), stable)
        return self._at[1]

    @property
    def provisional(self) -> bool:
        self.ready()
        return not self._at[2]

    def _leaving(self, t: float) -> bool:
        """Whether, by the prediction, the object passes through reach and out of it within PROVISIONAL_HORIZON
        of t (s): waiting for a stable ω would let it go by."""
        ts = t + np.arange(0.0, PROVISIONAL_HORIZON, STEP)
        reach = self.reachable(np.asarray(self.predictor.predict(ts)), ts)
        return bool(reach.any() and not reach[-1])
