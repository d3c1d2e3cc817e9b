"""Change detection on a fit's innovations (pure numpy): a CUSUM of normalised innovations.

Before each observation is absorbed, its innovation e = y − φᵀθ (one value per measured coordinate) is compared
with what the fit expects of it if nothing changed: Var(eᵢ) = σ² (1 + φᵢᵀ P S P φᵢ), the measurement noise plus the
prediction's own uncertainty (the sandwich of dgrasp.predict.rls.PathRLS.prediction_std). The normalised
innovation squared z = Σ eᵢ² / Var(eᵢ) is χ²-distributed with m degrees of freedom (mean m) while the motion
is the one fitted. Page's CUSUM accumulates its excess,

    g ← max(0, g + z − m − k),    alarm when g > h,

and the onset of the change is estimated as the last time g left zero [1]_. After an alarm the statistic starts
again from zero. σ is the fit's own residual estimate (the caller's), floored at `sigma_floor` so a clean
simulation cannot make every wobble significant; once the fit restarts, the σ it had before the change is kept
until the new fit has `warmup` observations of its own.

A sudden change of speed v → v + Δv makes the along-path innovation grow as Δv·(t − t_c), so z grows
quadratically and the alarm comes within a few observations; a slow drift of the speed is absorbed by the fit for
longer. docs/profiles.md gives measured false-alarm rates and delays.

References
----------
.. [1] E. S. Page, "Continuous inspection schemes", Biometrika 41 (1954); M. Basseville and I. Nikiforov,
   "Detection of Abrupt Changes: Theory and Application" (1993), ch. 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dgrasp import registry
from dgrasp.predict.features import check_count, check_real


@dataclass(frozen=True)
class Detection:
    """An alarm: at the observation of time `t` (s); the change began, by the statistic, at `onset` (s)."""

    t: float
    onset: float


class CusumDetector:
    """Page's CUSUM on normalised innovations squared (see the module docstring).

    Parameters
    ----------
    threshold : float
        Alarm threshold h (> 0), in units of the normalised innovation.
    drift : float
        Allowance k (>= 0) above the mean m of z that each observation may add without raising g.
    warmup : int
        Observations a fit must have absorbed before its innovations are tested (>= 1).
    sigma_floor : float
        Smallest noise standard deviation assumed (m, > 0).

    Attributes
    ----------
    g : float
        The statistic.
    detections : list of Detection
        Every alarm so far.
    """

    def __init__(self, threshold: float = 35.0, drift: float = 2.0, warmup: int = 10, sigma_floor: float = 5e-4):
        self.threshold = check_real("threshold", threshold, lambda v: v > 0, "a finite number > 0")
        self.drift = check_real("drift", drift, lambda v: v >= 0, "a finite number >= 0")
        self.warmup = check_count("warmup", warmup, 1)
        self.sigma_floor = check_real("sigma_floor", sigma_floor, lambda v: v > 0, "a finite number > 0")
        self.reset()

    def reset(self) -> None:
        """Forget everything (a new trial)."""
        self.g = 0.0
        self.last_z = math.nan  # the latest normalised innovation squared
        self.rise = math.nan  # when g last left zero (s)
        self.sigma_ref = math.nan  # σ of the fit before the latest restart (m)
        self.detections: list[Detection] = []

    def test(self, t: float, innovation, spread, sigma: float, fit_n: int) -> Detection | None:
        """Test the observation at time t (s) before it is absorbed.

        `innovation` (m, shape (m,)) is y − φᵀθ per coordinate; `spread` (shape (m,)) is φᵢᵀPSPφᵢ, the
        prediction's variance per unit noise variance; `sigma` the fit's residual standard deviation (m; NaN or
        inf when it cannot be estimated yet); `fit_n` the observations the fit has absorbed. Returns the
        Detection on an alarm, else None.
        """
        young = fit_n < self.warmup or not math.isfinite(sigma)
        if young and not math.isfinite(self.sigma_ref):
            return None
        s = max(self.sigma_ref if young else sigma, self.sigma_floor)
        e = np.asarray(innovation, dtype=float)
        z = float(np.sum(e * e / (s * s * (1.0 + np.asarray(spread, dtype=float)))))
        self.last_z = z
        was = self.g
        self.g = max(0.0, self.g + z - e.size - self.drift)
        if was == 0.0 and self.g > 0.0:
            self.rise = t
        if self.g <= self.threshold:
            return None
        found = Detection(float(t), float(self.rise))
        self.detections.append(found)
        self.g, self.rise = 0.0, math.nan
        self.sigma_ref = s
        return found

    @property
    def first(self) -> float:
        """Time of the first alarm (s); NaN if none."""
        return self.detections[0].t if self.detections else math.nan


def no_detector(spec) -> None:
    return None


def cusum_detector(spec) -> CusumDetector:
    p = spec.predictor
    return CusumDetector(p.detect_threshold, p.detect_drift, warmup=p.min_observations)


def make_detector(spec) -> CusumDetector | None:
    """The detector `predictor.detector` names (None for off)."""
    return registry.load("detector", spec.predictor.detector)(spec)
