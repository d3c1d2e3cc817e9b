"""Recursive Least Squares fit and extrapolation of an object's 2-D path.

As in the paper [1]_, each coordinate of the path is a hybrid of a polynomial and one sinusoid,

    x(t) = θ₀ + θ₁ τ + … + θ_d τ^d + θ_c cos ωs + θ_s sin ωs,   s = t − t₀,  τ = s / time_scale,

fitted with exponentially weighted Recursive Least Squares. :class:`RLS` holds the update
equations; :class:`HybridRLS` fits one coordinate and :class:`PathRLS` both at once, with a
choice of where the sinusoid goes (the `oscillation` structure):

``"both"``
    each axis has its own cos/sin pair (the paper's model);
``"x"``, ``"y"``
    only that axis has the pair, the other is polynomial only (a sway across a straight track);
``"circle"``
    one rotating pair shared by both axes: x = cx(t) + a cos ωs − b sin ωs and
    y = cy(t) + a sin ωs + b cos ωs, i.e. a circle of radius √(a² + b²) around a polynomial
    centre, counter-clockwise for ω > 0 and clockwise for ω < 0.

:class:`PathPredictor` adds the paper's convergence test, estimation of ω (:func:`estimate_omega`)
and, for circles, the choice of the direction of rotation.

References
----------
.. [1] "2D Deterministic Path-based Dynamic Object Grasping" (the paper this project reproduces),
   section on path estimation with Recursive Least Squares.
"""

from __future__ import annotations

import numpy as np

from dgrasp.predict import features as F
from dgrasp.predict.features import (
    ONE_AXIS,
    OSCILLATION,
    check_count,
    check_degree,
    check_oscillation,
    check_real,
    finite,
)

__all__ = ["RLS", "HybridRLS", "PathRLS"]


class RLS:
    """Exponentially weighted Recursive Least Squares on feature rows, the update equations of [1]_.

    An observation is made at one time and may measure several values (e.g. x and y); its rows
    φ₁ … φ_m are absorbed as m scalar updates

        K = Pφ / (λ' + φᵀPφ),   θ ← θ + K (y − φᵀθ),   P ← (P − KφᵀP) / λ',

    with λ' = λ for the first row and λ' = 1 for the others, so that λ discounts once per
    observation time. From θ = 0 and P = δI, after n observations θ minimises

        Σₖ λ^(n−k) ‖yₖ − Φₖθ‖² + λⁿ δ⁻¹ ‖θ‖²,

    i.e. solves (Σₖ λ^(n−k) ΦₖᵀΦₖ + λⁿδ⁻¹I) θ = Σₖ λ^(n−k) Φₖᵀyₖ, and P is the inverse of that
    matrix. `cost` is the minimum itself, accumulated as cost ← λ'·cost + e·ε per scalar update,
    with ε = λ' e / (λ' + φᵀPφ) the a-posteriori error.

    Parameters
    ----------
    n_features : int
        Length of θ, >= 1.
    lam : float
        Forgetting factor λ, 0 < λ <= 1 (1: no forgetting).
    delta : float
        Initial covariance scale δ > 0; large means a weak prior.

    Attributes
    ----------
    theta : ndarray, shape (n_features,)
        Coefficient estimate θ.
    P : ndarray, shape (n_features, n_features)
        Inverse-information matrix P (kept symmetric).
    K : ndarray or None
        Gain of the latest scalar update.
    n : int
        Number of observations (times) absorbed.
    cost : float
        Weighted residual cost plus prior term at θ, as above.
    S : ndarray, shape (n_features, n_features)
        Σₖ λ^(2(n−k)) ΦₖᵀΦₖ, so that the covariance of θ is σ² P S P.
    weight : float
        Σ λ^(n−k) over the scalar measurements (2n for paths and λ = 1).
    """

    def __init__(self, n_features: int, lam: float = 1.0, delta: float = 1e8):
        self.n_features = check_count("n_features", n_features, 1)
        self.lam = check_real("lam", lam, lambda v: 0 < v <= 1, "in (0, 1]")
        self.delta = check_real("delta", delta, lambda v: v > 0, "a finite number > 0")
        self.reset()

    def reset(self) -> None:
        """Forget all observations: θ = 0, P = δI."""
        self.theta = np.zeros(self.n_features)
        self.P = self.delta * np.eye(self.n_features)
        self.K = None
        self.n = 0
        self.cost = 0.0
        self.S = np.zeros((self.n_features, self.n_features))  # Σ λ^(2(n−k)) φφᵀ: for the estimate's covariance
        self.weight = 0.0  # Σ λ^(n−k) over scalar rows: the weighted number of measurements

    def absorb(self, rows, values) -> np.ndarray:
        """Absorb one observation: `rows` (m, n_features) or (n_features,), `values` (m,) or scalar.

        Returns the a-priori errors y − φᵀθ of the rows, shape (m,), each against θ as updated by
        the rows before it. The caller checks that the values are finite.
        """
        rows = np.atleast_2d(rows)
        values = np.atleast_1d(np.asarray(values, dtype=float))
        errors = np.empty(values.size)
        lam = self.lam
        for i, (phi, y) in enumerate(zip(rows, values, strict=True)):
            error = y - phi @ self.theta
            Pphi = self.P @ phi
            denom = lam + phi @ Pphi
            self.K = Pphi / denom  # K = Pφ / (λ + φᵀPφ)
            self.theta = self.theta + self.K * error  # θ ← θ + K e
            P = self.P - self.K[:, None] * Pphi  # P ← (P − KφᵀP) / λ  (the outer product, broadcast)
            if lam != 1.0:  # x / 1 and 1 · x are exact: skipping them leaves every bit as it was
                P /= lam
                self.cost *= lam
                self.S = (lam * lam) * self.S
                self.weight *= lam
            self.P = 0.5 * (P + P.T)
            self.cost = self.cost + lam * error * error / denom
            self.S = self.S + phi[:, None] * phi  # S ← λ'² S + φφᵀ
            self.weight = self.weight + 1.0
            errors[i] = error
            lam = 1.0
        self.n += 1
        return errors

    def absorb_all(self, rows, values) -> None:
        """From the reset state, absorb N observations at once: `rows` (N, m, n_features), `values` (N, m).

        In exact arithmetic the state is that of N calls of `absorb`: with weights w_k = λ^(N−1−k), θ solves
        (λᴺ/δ I + Σ w_k φφᵀ) θ = Σ w_k φ y, P is that matrix's inverse, S = Σ w_k² φφᵀ, and the cost is the
        recursion's own identity, Σ w_k (y − φᵀθ)² + λᴺ/δ θᵀθ. One solve instead of N·m rank-one updates; the
        floating point differs from the recursion in the last bits (tests/predict/test_rls.py compares them).
        """
        if self.n:
            raise ValueError("absorb_all starts from the reset state (n = 0)")
        rows, values = np.asarray(rows, dtype=float), np.asarray(values, dtype=float)
        N = len(rows)
        if N == 0:
            return
        w = self.lam ** np.arange(N - 1, -1, -1, dtype=float)
        prior = self.lam**N / self.delta
        A = np.einsum("k,kri,krj->ij", w, rows, rows) + prior * np.eye(self.n_features)
        self.theta = np.linalg.solve(A, np.einsum("k,kri,kr->i", w, rows, values))
        P = np.linalg.inv(A)
        self.P = 0.5 * (P + P.T)
        residuals = values - rows @ self.theta
        self.cost = float(w @ np.sum(residuals**2, axis=1) + prior * self.theta @ self.theta)
        self.S = np.einsum("k,kri,krj->ij", w * w, rows, rows)
        self.weight = float(w.sum() * rows.shape[1])
        self.n, self.K = N, None


class HybridRLS(RLS):
    """RLS fit of one coordinate with the hybrid model of [1]_.

    The features are φ(t) = [1, τ, …, τ^degree, cos ωs, sin ωs] with s = t − t₀ (s), t₀ the time
    of the first observation and τ = s / time_scale; the trig pair is omitted when ω = 0. Each
    observation applies the update of :class:`RLS` once, the exact equations of the paper, so θ
    solves (ΦᵀWΦ + λⁿδ⁻¹I) θ = ΦᵀW y with W = diag(λ^(n−k)).

    Measuring time from t₀ and scaling the polynomial columns by `time_scale` only re-parameterises
    the model: the function space (polynomials of degree `degree` plus a sinusoid of frequency ω) is
    the same as with absolute time, so the predictions equal those of the plain formulation of the
    paper wherever that is numerically well conditioned. The exception is the prior: P(0) = δI is
    a prior on the rescaled coefficients, so for finite δ the regularisation differs from δI on the
    absolute-time coefficients. With large δ (the default 1e8) the difference is negligible.

    Parameters
    ----------
    degree : int
        Polynomial degree, >= 0.
    omega : float
        Angular frequency ω of the trig pair (rad/s), >= 0; 0 means no trig columns.
    lam, delta : float
        Forgetting factor and initial covariance scale, as in :class:`RLS`.
    time_scale : float
        Seconds per unit of τ in the polynomial columns, > 0.

    Attributes
    ----------
    theta, P, K, n, cost
        As in :class:`RLS`.
    t0 : float or None
        Time of the first observation (s).

    Notes
    -----
    Extrapolation is valid near the data: far beyond it a polynomial of degree >= 2 diverges.
    Before any observation θ = 0, so `predict` returns zeros.
    """

    def __init__(self, degree: int, omega: float, lam: float = 1.0, delta: float = 1e8, time_scale: float = 1.0):
        self.degree = check_degree(degree)
        self.omega = check_real("omega", omega, lambda v: v >= 0, "a finite number >= 0")
        self.time_scale = check_real("time_scale", time_scale, lambda v: v > 0, "a finite number > 0")
        super().__init__(self.degree + 1 + (2 if self.omega > 0 else 0), lam, delta)

    def reset(self) -> None:
        """Forget all observations: θ = 0, P = δI."""
        super().reset()
        self.t0 = None

    def features(self, t) -> np.ndarray:
        """φ(t): shape (n_features,) for a scalar time t (s), t.shape + (n_features,) for an array."""
        t0 = 0.0 if self.t0 is None else self.t0
        s = np.asarray(t, dtype=float) - t0
        return F.features(s, (self.degree,), self.omega, ONE_AXIS, self.time_scale)[..., 0, :]

    def update(self, t: float, y: float) -> float:
        """Absorb the observation y at time t (s) and return the a-priori error y − φᵀθ.

        Raises ValueError, leaving the state unchanged, if t or y is not finite.
        """
        t, y = finite(t=t, y=y)
        if self.t0 is None:
            self.t0 = t
        return float(self.absorb(self.features(t), y)[0])

    def predict(self, t):
        """φ(t)ᵀθ: a float for a scalar time, an array of the same shape for an array of times."""
        y = self.features(t) @ self.theta
        return float(y) if np.ndim(y) == 0 else y


class PathRLS(RLS):
    """RLS fit of both coordinates of a 2-D path with one stacked parameter vector.

    θ = [poly_x (degree_x + 1), poly_y (degree_y + 1), oscillation coefficients]. An observation
    (t, x, y) is absorbed by :class:`RLS` as two scalar updates with the rows

        φx = [τ⁰ … τ^dx, 0 … 0, cos ωs · E_x[0] + sin ωs · E_x[1]],
        φy = [0 … 0, τ⁰ … τ^dy, cos ωs · E_y[0] + sin ωs · E_y[1]],

    where (E_x, E_y) place the trig features as chosen by `oscillation` (see the module
    docstring); λ discounts once per observation. With ``"both"``, ``"x"`` or ``"y"`` the two
    axes share no coefficient and P stays block-diagonal, so the fit equals one
    :class:`HybridRLS` per axis (with ω = 0 on an axis without the pair). With ``"circle"`` the
    axes share (a, b): x = cx + a cos ωs − b sin ωs, y = cy + a sin ωs + b cos ωs, a rotation at
    rate ω, counter-clockwise for ω > 0 and clockwise for ω < 0. With ω = 0 the trig features are
    left out for every structure.

    Parameters
    ----------
    degree : int or (int, int)
        Polynomial degree of both axes, or (degree_x, degree_y); each >= 0.
    omega : float
        Angular frequency ω (rad/s): >= 0, or any finite value with ``"circle"``, whose sign is
        the direction of rotation.
    oscillation : {"both", "x", "y", "circle"}
        Where the sinusoid goes.
    lam, delta : float
        Forgetting factor and initial covariance scale, as in :class:`RLS`.
    time_scale : float
        Seconds per unit of τ in the polynomial columns, > 0.

    Attributes
    ----------
    theta, P, K, n, cost
        As in :class:`RLS`; `n` counts observations, each two scalar updates.
    t0 : float or None
        Time of the first observation (s).
    """

    def __init__(
        self,
        degree: int | tuple[int, int],
        omega: float,
        oscillation: str = "both",
        lam: float = 1.0,
        delta: float = 1e8,
        time_scale: float = 1.0,
    ):
        self.degree = check_degree(degree, 2)
        self.oscillation = check_oscillation(oscillation)
        if oscillation == "circle":
            self.omega = check_real("omega", omega, lambda v: True, "a finite number")
        else:
            self.omega = check_real("omega", omega, lambda v: v >= 0, "a finite number >= 0 (or any with 'circle')")
        self.time_scale = check_real("time_scale", time_scale, lambda v: v > 0, "a finite number > 0")
        self._maps = OSCILLATION[self.oscillation]
        n_trig = self._maps.shape[-1] if self.omega != 0 else 0
        super().__init__(sum(self.degree) + 2 + n_trig, lam, delta)

    def reset(self) -> None:
        """Forget all observations: θ = 0, P = δI."""
        super().reset()
        self.t0 = None

    def features(self, t) -> np.ndarray:
        """Rows [φx, φy] at time t (s): shape (2, n_features) for a scalar, t.shape + (2, n_features)."""
        t0 = 0.0 if self.t0 is None else self.t0
        return F.features(np.asarray(t, dtype=float) - t0, self.degree, self.omega, self._maps, self.time_scale)

    def update(self, t: float, x: float, y: float) -> np.ndarray:
        """Absorb the position (x, y) (m) observed at time t (s); return the a-priori errors, shape (2,).

        Raises ValueError, leaving the state unchanged, if t, x or y is not finite.
        """
        t, x, y = finite(t=t, x=x, y=y)
        if self.t0 is None:
            self.t0 = t
        return self.absorb(self.features(t), (x, y))

    def update_all(self, t, x, y) -> None:
        """From the reset state, absorb the observations (t_k, x_k, y_k) (s, m; finite) at once (see `absorb_all`)."""
        t = np.asarray(t, dtype=float)
        if self.t0 is None and t.size:
            self.t0 = float(t[0])
        self.absorb_all(self.features(t), np.stack([np.asarray(x, dtype=float), np.asarray(y, dtype=float)], axis=1))

    def predict(self, t) -> np.ndarray:
        """Positions (m): shape (2,) for a scalar time t (s), t.shape + (2,) for an array."""
        return self.features(t) @ self.theta

    def row_spread(self, t) -> np.ndarray:
        """φᵢᵀ P S P φᵢ for each row at time t (s), shape (2,): each coordinate's prediction variance per unit
        noise variance (the innovation's variance is σ² (1 + this))."""
        phi = self.features(t)
        return np.einsum("ij,jk,ik->i", phi, self.P @ self.S @ self.P, phi)

    def residual_std(self) -> float:
        """σ̂ (m): the weighted residuals' standard deviation, √(cost / (Σ λ^(n−k) − trace(P S))); inf while there
        are too few measurements to estimate it."""
        dof = self.weight - float(np.trace(self.P @ self.S))
        if dof <= 1e-9 * max(self.weight, 1.0):
            return float("inf")
        return float(np.sqrt(max(self.cost, 0.0) / dof))

    def prediction_std(self, t) -> np.ndarray:
        """Standard error of the predicted position (m, 2-D RMS) at times t (s), shape t.shape.

        The weighted estimate θ = P Σ λ^(n−k) φₖ yₖ has covariance σ² P S P with S = Σ λ^(2(n−k)) φₖφₖᵀ (the
        sandwich; it is σ² P when λ = 1), so the prediction's is σ² trace(Φ(t) P S P Φ(t)ᵀ). The noise variance
        σ̂² = cost / (Σ λ^(n−k) − trace(P S)) is unbiased for weighted residuals (2n − p when λ = 1). inf while
        there are too few measurements to estimate it. A negative variance beyond rounding is an error, never a
        zero that would pass a convergence test.
        """
        phi = self.features(t)
        PS = self.P @ self.S
        cov = PS @ self.P
        cov = 0.5 * (cov + cov.T)
        spread = np.einsum("...ij,jk,...ik->...", phi, cov, phi)
        dof = self.weight - float(np.trace(PS))
        if dof <= 1e-9 * max(self.weight, 1.0):
            return np.full(spread.shape, np.inf)
        scale = np.einsum("...ij,...ij->...", phi, phi) * float(np.abs(np.diag(cov)).max())
        if np.any(spread < -1e-9 * scale - 1e-300) or self.cost < 0:
            raise FloatingPointError(f"negative prediction variance ({float(np.min(spread)):.3g}): P lost its rank")
        return np.sqrt(np.clip(spread, 0.0, None) * self.cost / dof)
