"""Prediction of a 2-D path from timed observations: RLS fits, the paper's convergence test, ω estimation.

See :class:`PathPredictor`; the estimators are in :mod:`dgrasp.predict.rls`, ω in :mod:`dgrasp.predict.omega`.
"""

from __future__ import annotations

import math

import numpy as np

from dgrasp.predict.change import CusumDetector, Detection
from dgrasp.predict.features import check_count, check_degree, check_oscillation, check_real, finite
from dgrasp.predict.omega import estimate_omega
from dgrasp.predict.rls import PathRLS

ESS_FULL = 0.95  # with λ < 1 the memory is full once the effective sample size reaches this share of its limit


class PathPredictor:
    """Predict a 2-D path from timed (x, y) observations with a :class:`PathRLS`.

    With the default ``oscillation="both"`` the fit equals one :class:`HybridRLS` per coordinate,
    the paper's model; ``"x"``, ``"y"`` and ``"circle"`` are the structures of the module docstring.

    `converged` implements the paper's "while RLS has not converged: update": it is true once at
    least `min_observations` have been received and, for `converge_count` consecutive updates, the
    predicted position on a grid of 20 times from the latest observation time to that time plus
    `horizon` moved by less than `converge_tol` (max over the grid of the Euclidean change); in
    "auto" mode ω must also be stable (below).

    **Direction of a circle.** With ``oscillation="circle"`` the given or estimated ω is a
    magnitude; the predictor runs two fitters, at +|ω| (counter-clockwise) and −|ω| (clockwise),
    and after every observation uses the one with the lower weighted residual cost
    (:attr:`RLS.cost`; on a tie +|ω|). The choice is thus remade at each observation from all data
    so far, deterministically; from 1 s of 2 mm data on the test circle it was right for all 20
    seeds tested in each direction.

    **Auto ω.** With ``omega="auto"`` every observation is buffered. Once `omega_auto_min_obs`
    exist, and then every `omega_refresh` observations, |ω| is estimated from the whole buffer with
    :func:`estimate_omega` (the structure's residual); if it changed, the fitters are rebuilt by
    rebuilding them from the buffer, so the state equals having known that ω from the start. `converged`
    then also needs the relative change of |ω| at the latest re-estimate to be below `omega_tol`
    (so at least two estimates). A re-estimate costs one :func:`estimate_omega` call plus, if ω
    changed, a batch solve over all N buffered observations: O(N) each, O(N²/omega_refresh) over a
    trial (docs/rls.md gives measured times).

    Parameters
    ----------
    degree : int or (int, int)
        Polynomial degree of both axes, or (degree_x, degree_y); each >= 0 (with "auto" use >= 1
        on an axis that may move in a straight line, so a line is representable without a
        sinusoid).
    omega : float or "auto"
        Angular frequency (rad/s), >= 0 (a magnitude with "circle"), or "auto" to estimate it.
    oscillation : {"both", "x", "y", "circle"}
        Where the sinusoid goes, as in :class:`PathRLS`; "both" is the paper's model.
    lam, delta, time_scale : float
        Forgetting factor, initial covariance scale and polynomial time unit (s) of the fit.
    converge_tol : float
        Convergence threshold on the change of the predicted position (m), > 0.
    min_observations : int
        Observations required before `converged` can be true, >= 1.
    horizon : float
        Planning horizon (s) over which the prediction is checked, >= 0.
    converge_count : int
        Consecutive small changes required, >= 1.
    omega_auto_min_obs : int
        Observations before the first estimate of ω in "auto" mode (default 30, 1 s at 30 Hz);
        >= max degree + 4.
    omega_bounds : tuple of float
        Search range of |ω| (rad/s) in "auto" mode.
    omega_refresh : int
        Observations between re-estimates of ω in "auto" mode, >= 1.
    converge_std : float or None
        If given, `converged` also needs the standard error of the prediction (m, from the fit's covariance and
        residuals, see PathRLS.prediction_std) to stay below it over the horizon: changes between consecutive
        updates can be small while the estimate is still far off.
    omega_stable : int
        Consecutive re-estimates whose relative change is below `omega_tol` before ω counts as stable (default 3:
        two estimates from mostly the same data can agree on a wrong ω).
    omega_tol : float
        Relative change of |ω| at the latest re-estimate below which ω counts as stable, > 0.
    detector : CusumDetector or None
        Tests every observation's innovation before it is absorbed (dgrasp.predict.change); on an alarm the fit
        restarts from the observations since the change's estimated onset (the older ones are forgotten), and ω
        in "auto" mode is re-estimated from those alone.

    **Forgetting and convergence.** With λ < 1 the fit remembers an effective sample of at most
    n_eff = (1 + λ)/(1 − λ) observations (n_eff = (Σw)²/Σw² with weights w = λ^(n−k)), so the prediction's
    standard error has a floor that `converge_std` may lie below. Convergence then needs n_eff >=
    `min_observations`, and the standard-error test is met either by the threshold or by a full memory (n_eff
    at ESS_FULL of its limit): the fit is then as certain as its memory allows, and the paper's test of
    settled predictions decides alone. With λ = 1, n_eff = n and nothing changes.

    Attributes
    ----------
    n : int
        Observations received.
    last_t : float or None
        Time of the latest observation (s).

    Notes
    -----
    Extrapolation is valid near the data; far beyond it a polynomial of degree >= 2 diverges.
    The same observations always give the same state and predictions.
    """

    _GRID = 20

    def __init__(
        self,
        degree: int | tuple[int, int] = 1,
        omega: float | str = 0.0,
        oscillation: str = "both",
        lam: float = 1.0,
        delta: float = 1e8,
        converge_tol: float = 2e-3,
        min_observations: int = 10,
        horizon: float = 1.0,
        converge_count: int = 3,
        omega_auto_min_obs: int = 30,
        omega_bounds: tuple[float, float] = (0.1, 20.0),
        time_scale: float = 1.0,
        omega_refresh: int = 10,
        omega_tol: float = 0.005,
        omega_stable: int = 3,
        converge_std: float | None = None,
        detector: CusumDetector | None = None,
    ):
        self.auto = isinstance(omega, str)
        if self.auto and omega != "auto":
            raise ValueError(f'omega must be a number >= 0 or "auto", got {omega!r}')
        if not self.auto:
            check_real("omega", omega, lambda v: v >= 0, 'a finite number >= 0 or "auto"')
        self.degree = check_degree(degree, 2)
        self.oscillation = check_oscillation(oscillation)
        self._rls_args = dict(
            degree=self.degree, oscillation=self.oscillation, lam=lam, delta=delta, time_scale=time_scale
        )
        PathRLS(omega=0.0, **self._rls_args)  # validates
        self.converge_tol = check_real("converge_tol", converge_tol, lambda v: v > 0, "a finite number > 0")
        self.min_observations = check_count("min_observations", min_observations, 1)
        self.horizon = check_real("horizon", horizon, lambda v: v >= 0, "a finite number >= 0")
        self.converge_count = check_count("converge_count", converge_count, 1)
        self.omega_auto_min_obs = check_count("omega_auto_min_obs", omega_auto_min_obs, max(self.degree) + 4)
        lo, hi = omega_bounds
        check_real("omega_bounds[0]", lo, lambda v: v > 0, "a finite number > 0")
        check_real("omega_bounds[1]", hi, lambda v: v > lo, "a finite number > omega_bounds[0]")
        self.omega_bounds = (float(lo), float(hi))
        self.omega_refresh = check_count("omega_refresh", omega_refresh, 1)
        self.omega_tol = check_real("omega_tol", omega_tol, lambda v: v > 0, "a finite number > 0")
        self.omega_stable = check_count("omega_stable", omega_stable, 1)
        self.converge_std = (
            None
            if converge_std is None
            else check_real("converge_std", converge_std, lambda v: v > 0, "a finite number > 0 or None")
        )
        self._omega_given = None if self.auto else float(omega)
        self.lam = float(lam)
        self.detector = detector
        self.reset()

    def reset(self) -> None:
        """Forget all observations (in "auto" mode also the estimated ω)."""
        self._magnitude = self._omega_given  # |ω| in use; None until estimated
        self._omega_change = math.inf  # relative change of |ω| at the latest estimate
        self._omega_streak = 0  # consecutive estimates whose change was below omega_tol
        self._fitters = None if self.auto else self._make_fitters()
        self._best = 0
        self._buffer = []
        self._since = 0  # the current fit absorbs self._buffer[self._since:]
        self.settling = False  # a change was detected and the new fit has not converged yet
        self.n = 0
        self.last_t = None
        self._streak = 0
        if self.detector is not None:
            self.detector.reset()

    @property
    def omega(self) -> float | None:
        """ω in use (rad/s); with "circle" signed by the chosen direction (< 0: clockwise). None in
        "auto" mode until estimated."""
        return None if self._fitters is None else self._fitters[self._best].omega

    def _make_fitters(self) -> tuple[PathRLS, ...]:
        signs = (1.0, -1.0) if self.oscillation == "circle" and self._magnitude != 0 else (1.0,)
        return tuple(PathRLS(omega=sign * self._magnitude, **self._rls_args) for sign in signs)

    def update(self, t: float, x: float, y: float) -> None:
        """Absorb the position (x, y) (m) observed at time t (s); ValueError if any is not finite."""
        t, x, y = finite(t=t, x=x, y=y)
        self.n += 1
        self.last_t = t
        self._buffer.append((t, x, y))
        found = self._test(t, x, y) if self._fitters is not None and self.detector is not None else None
        if found is not None:
            self._restart(found)
        elif self._fitters is not None:
            self._absorb(t, x, y)
        if not self.auto:
            return
        due = len(self._buffer) - self._since - self.omega_auto_min_obs
        if due >= 0 and due % self.omega_refresh == 0:
            obs = np.array(self._buffer[self._since :])
            omega = estimate_omega(obs[:, 0], obs[:, 1:], self.degree, *self.omega_bounds, oscillation=self.oscillation)
            magnitude, old = abs(omega), self._magnitude
            if old is not None:
                top = max(magnitude, old)
                self._omega_change = abs(magnitude - old) / top if top > 0 else 0.0
                self._omega_streak = self._omega_streak + 1 if self._omega_change < self.omega_tol else 0
            if magnitude != old:
                self._magnitude = magnitude
                self._replay()

    def _test(self, t: float, x: float, y: float) -> Detection | None:
        """The detector's verdict on this observation against the fit in use, before it is absorbed."""
        fit = self._fitters[self._best]
        innovation = np.array([x, y]) - fit.predict(t)
        return self.detector.test(t, innovation, fit.row_spread(t), fit.residual_std(), fit.n)

    def _restart(self, found: Detection) -> None:
        """A change: forget the observations before its onset and refit from the rest (this one included)."""
        times = [row[0] for row in self._buffer]
        self._since = next(i for i, s in enumerate(times) if s >= found.onset)
        self.settling = True
        if self.auto:
            self._omega_streak = 0
        self._replay()

    @property
    def fit_n(self) -> int:
        """Observations absorbed by the fit in use (since the latest restart); 0 before a fit exists."""
        return 0 if self._fitters is None else self._fitters[self._best].n

    @property
    def detections(self) -> list[Detection]:
        """The detector's alarms so far (empty without a detector)."""
        return [] if self.detector is None else list(self.detector.detections)

    def _replay(self) -> None:
        """Rebuild the fitters at the current ω from the buffer: all but the last `converge_count` observations in
        one batch solve (the recursion's state, see PathRLS.update_all), those one by one, since the streak depends
        only on the last `converge_count` changes (it is capped there)."""
        self._fitters = self._make_fitters()
        self._best = 0
        self._streak = 0
        rows = self._buffer[self._since :]
        tail = max(len(rows) - self.converge_count, 0)
        if tail:
            t, x, y = np.array(rows[:tail]).T
            for fitter in self._fitters:
                fitter.update_all(t, x, y)
            self._best = self._least_cost()
        for row in rows[tail:]:
            self._absorb(*row)

    def _step(self, t: float, x: float, y: float) -> None:
        for fitter in self._fitters:
            fitter.update(t, x, y)
        self._best = self._least_cost()

    def _least_cost(self) -> int:
        """The fitter in use: the one of least cost (the first on a tie; a circle's two directions)."""
        return min(range(len(self._fitters)), key=lambda i: self._fitters[i].cost)

    def _absorb(self, t: float, x: float, y: float) -> None:
        """Absorb one observation and update the streak of small changes of the prediction."""
        grid = t + self._ahead()
        old, old_theta = self._best, self._fitters[self._best].theta.copy()
        self._step(t, x, y)
        new = self._fitters[self._best]
        F = new.features(grid)
        if self._best == old:
            moved = F @ (new.theta - old_theta)
        else:  # the other direction of a circle now fits better
            moved = F @ new.theta - self._fitters[old].features(grid) @ old_theta
        change = float(np.max(np.linalg.norm(moved, axis=-1)))
        self._streak = min(self._streak + 1, self.converge_count) if change < self.converge_tol else 0

    def converged(self, provisional: bool = False) -> bool:
        """True when the prediction over the horizon has settled (see the class docstring). `provisional`: all
        but the stability of an auto ω (the fit has settled on the latest estimate, which may still move)."""
        omega_ok = provisional or not self.auto or self._omega_streak >= self.omega_stable
        ok = (
            self._fitters is not None
            and self.effective_n() >= self.min_observations
            and self._streak >= self.converge_count
            and omega_ok
            and (self.converge_std is None or self._memory_full() or self._std_ok())
        )
        if ok and not provisional:
            self.settling = False
        return ok

    def _std_ok(self) -> bool:
        return float(np.max(self.uncertainty(self._grid()))) < self.converge_std

    def effective_n(self) -> float:
        """Effective sample size of the fit in use, (Σw)²/Σw² over its observations' weights λ^(n−k) (= n at λ = 1)."""
        n = 0 if self._fitters is None else self._fitters[self._best].n
        lam = self.lam
        if lam == 1.0 or n == 0:
            return float(n)
        return (1 + lam) / (1 - lam) * (1 - lam**n) / (1 + lam**n)

    def _memory_full(self) -> bool:
        return self.lam < 1.0 and self.effective_n() >= ESS_FULL * (1 + self.lam) / (1 - self.lam)

    def _grid(self) -> np.ndarray:
        return self.last_t + self._ahead()

    def _ahead(self) -> np.ndarray:
        """The convergence test's offsets from now (s): _GRID over the horizon, computed once per horizon."""
        if getattr(self, "_ahead_of", None) != self.horizon:
            self._ahead_of, self._offsets = self.horizon, np.linspace(0.0, self.horizon, self._GRID)
        return self._offsets

    def uncertainty(self, ts) -> np.ndarray:
        """Standard error (m) of the prediction at times ts (s): see PathRLS.prediction_std."""
        if self._fitters is None:
            return np.full(np.shape(np.atleast_1d(ts)), np.inf)
        return self._fitters[self._best].prediction_std(np.atleast_1d(np.asarray(ts, dtype=float)))

    def predict(self, ts) -> np.ndarray:
        """Predicted positions (m), shape (N, 2), at times `ts` (s, scalar or shape (N,)).

        Raises RuntimeError before any observation, and in "auto" mode before ω is estimated.
        """
        if self.n == 0:
            raise RuntimeError("no prediction yet: no observation received")
        if self._fitters is None:
            raise RuntimeError(
                f"no prediction yet: omega is estimated after {self.omega_auto_min_obs} observations, have {self.n}"
            )
        return self._fitters[self._best].predict(np.atleast_1d(np.asarray(ts, dtype=float)))
