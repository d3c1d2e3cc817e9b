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

import math
from numbers import Integral, Real

import numpy as np

__all__ = ["RLS", "HybridRLS", "PathPredictor", "PathRLS", "estimate_omega"]

# Where the oscillation enters each axis: axis j's trig features are cos ωs · E[j, 0] + sin ωs · E[j, 1],
# shape (axes, 2, m) per structure. The coefficients follow the polynomial ones: θ = [poly_x, poly_y, osc].
_OSCILLATION = {
    "both": np.array([[[1, 0, 0, 0], [0, 1, 0, 0]], [[0, 0, 1, 0], [0, 0, 0, 1]]], dtype=float),
    "x": np.array([[[1, 0], [0, 1]], [[0, 0], [0, 0]]], dtype=float),
    "y": np.array([[[0, 0], [0, 0]], [[1, 0], [0, 1]]], dtype=float),
    "circle": np.array([[[1, 0], [0, -1]], [[0, 1], [1, 0]]], dtype=float),  # x: [cos, −sin], y: [sin, cos]
}
_ONE_AXIS = np.eye(2)[None]  # the trig map of HybridRLS


def _features(s, degrees, omega: float, maps, time_scale: float) -> np.ndarray:
    """Feature rows of relative times `s` (s): shape ``s.shape + (len(degrees), n_features)``.

    Row j has the polynomial of degree ``degrees[j]`` in its own block, zeros in the other blocks
    and, for ω ≠ 0, the trig features cos ωs · maps[j, 0] + sin ωs · maps[j, 1].
    """
    s = np.asarray(s, dtype=float)
    n_poly = sum(degrees) + len(degrees)
    out = np.zeros((*s.shape, len(degrees), n_poly + (maps.shape[-1] if omega != 0 else 0)))
    tau = (s / time_scale)[..., None]
    start = 0
    for j, d in enumerate(degrees):
        out[..., j, start : start + d + 1] = tau ** np.arange(d + 1)
        start += d + 1
    if omega != 0:
        ws = (omega * s)[..., None, None]
        out[..., n_poly:] = np.cos(ws) * maps[:, 0] + np.sin(ws) * maps[:, 1]
    return out


def _check_degree(degree, n_axes: int | None = None) -> tuple[int, ...] | int:
    """An int >= 0; with `n_axes`, also a sequence of `n_axes` of them. Returns a tuple for `n_axes`."""
    ok = lambda d: not isinstance(d, bool) and isinstance(d, Integral) and d >= 0  # noqa: E731
    if ok(degree):
        return int(degree) if n_axes is None else (int(degree),) * n_axes
    if n_axes is not None and isinstance(degree, tuple | list) and len(degree) == n_axes and all(map(ok, degree)):
        return tuple(int(d) for d in degree)
    what = "an integer >= 0" + ("" if n_axes is None else f" or a sequence of {n_axes} of them")
    raise ValueError(f"degree must be {what}, got {degree!r}")


def _check_oscillation(oscillation) -> str:
    if not isinstance(oscillation, str) or oscillation not in _OSCILLATION:
        raise ValueError(f"oscillation must be one of {', '.join(map(repr, _OSCILLATION))}; got {oscillation!r}")
    return oscillation


def _check_real(name: str, value, ok, requirement: str) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) or not ok(value):
        raise ValueError(f"{name} must be {requirement}, got {value!r}")
    return float(value)


def _check_count(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _finite(**values) -> list[float]:
    """The observation values as floats; ValueError naming the first that is not a finite number."""
    out = []
    for name, value in values.items():
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"observation {name} must be a real number, got {value!r}") from None
        if not math.isfinite(v):
            raise ValueError(f"observation {name} must be finite, got {v!r}; it was not absorbed")
        out.append(v)
    return out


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
    """

    def __init__(self, n_features: int, lam: float = 1.0, delta: float = 1e8):
        self.n_features = _check_count("n_features", n_features, 1)
        self.lam = _check_real("lam", lam, lambda v: 0 < v <= 1, "in (0, 1]")
        self.delta = _check_real("delta", delta, lambda v: v > 0, "a finite number > 0")
        self.reset()

    def reset(self) -> None:
        """Forget all observations: θ = 0, P = δI."""
        self.theta = np.zeros(self.n_features)
        self.P = self.delta * np.eye(self.n_features)
        self.K = None
        self.n = 0
        self.cost = 0.0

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
            P = (self.P - np.outer(self.K, Pphi)) / lam  # P ← (P − KφᵀP) / λ
            self.P = 0.5 * (P + P.T)
            self.cost = lam * self.cost + lam * error * error / denom
            errors[i] = error
            lam = 1.0
        self.n += 1
        return errors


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
        self.degree = _check_degree(degree)
        self.omega = _check_real("omega", omega, lambda v: v >= 0, "a finite number >= 0")
        self.time_scale = _check_real("time_scale", time_scale, lambda v: v > 0, "a finite number > 0")
        super().__init__(self.degree + 1 + (2 if self.omega > 0 else 0), lam, delta)

    def reset(self) -> None:
        """Forget all observations: θ = 0, P = δI."""
        super().reset()
        self.t0 = None

    def features(self, t) -> np.ndarray:
        """φ(t): shape (n_features,) for a scalar time t (s), t.shape + (n_features,) for an array."""
        t0 = 0.0 if self.t0 is None else self.t0
        s = np.asarray(t, dtype=float) - t0
        return _features(s, (self.degree,), self.omega, _ONE_AXIS, self.time_scale)[..., 0, :]

    def update(self, t: float, y: float) -> float:
        """Absorb the observation y at time t (s) and return the a-priori error y − φᵀθ.

        Raises ValueError, leaving the state unchanged, if t or y is not finite.
        """
        t, y = _finite(t=t, y=y)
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
        self.degree = _check_degree(degree, 2)
        self.oscillation = _check_oscillation(oscillation)
        if oscillation == "circle":
            self.omega = _check_real("omega", omega, lambda v: True, "a finite number")
        else:
            self.omega = _check_real("omega", omega, lambda v: v >= 0, "a finite number >= 0 (or any with 'circle')")
        self.time_scale = _check_real("time_scale", time_scale, lambda v: v > 0, "a finite number > 0")
        self._maps = _OSCILLATION[self.oscillation]
        n_trig = self._maps.shape[-1] if self.omega != 0 else 0
        super().__init__(sum(self.degree) + 2 + n_trig, lam, delta)

    def reset(self) -> None:
        """Forget all observations: θ = 0, P = δI."""
        super().reset()
        self.t0 = None

    def features(self, t) -> np.ndarray:
        """Rows [φx, φy] at time t (s): shape (2, n_features) for a scalar, t.shape + (2, n_features)."""
        t0 = 0.0 if self.t0 is None else self.t0
        return _features(np.asarray(t, dtype=float) - t0, self.degree, self.omega, self._maps, self.time_scale)

    def update(self, t: float, x: float, y: float) -> np.ndarray:
        """Absorb the position (x, y) (m) observed at time t (s); return the a-priori errors, shape (2,).

        Raises ValueError, leaving the state unchanged, if t, x or y is not finite.
        """
        t, x, y = _finite(t=t, x=x, y=y)
        if self.t0 is None:
            self.t0 = t
        return self.absorb(self.features(t), (x, y))

    def predict(self, t) -> np.ndarray:
        """Positions (m): shape (2,) for a scalar time t (s), t.shape + (2,) for an array."""
        return self.features(t) @ self.theta

    def prediction_std(self, t) -> np.ndarray:
        """Standard error of the predicted position (m, 2-D RMS) at times t (s), shape t.shape.

        sqrt(σ̂² · trace(Φ(t) P Φ(t)ᵀ)), with the noise variance σ̂² estimated from the weighted residual cost
        over the effective number of scalar measurements minus the number of coefficients; inf while there are
        too few measurements to estimate it.
        """
        phi = self.features(t)
        spread = np.einsum("...ij,jk,...ik->...", phi, self.P, phi)
        n_eff = self.n if self.lam == 1 else (1 - self.lam**self.n) / (1 - self.lam)
        dof = 2 * n_eff - self.n_features
        if dof <= 0:
            return np.full(spread.shape, np.inf)
        return np.sqrt(np.maximum(spread, 0.0) * max(self.cost, 0.0) / dof)


def estimate_omega(
    t,
    y,
    degree: int | tuple[int, ...],
    omega_min: float = 0.1,
    omega_max: float = 20.0,
    n_grid: int = 200,
    min_gain: float = 0.5,
    *,
    oscillation: str = "both",
) -> float:
    """Estimate the angular frequency ω of the model of :class:`PathRLS` from observations.

    For each ω on a geometric grid over [omega_min, omega_max] the model (polynomials plus the trig
    features placed as `oscillation` says) is fitted by linear least squares and its residual sum of
    squares (RSS) computed; the best grid point is refined by golden-section search between its
    neighbours. With ``"both"`` every column of `y` has its own pair and the RSS of the columns are
    added, so they share one ω. With ``"x"`` or ``"y"`` only that column of the (N, 2) `y` is used,
    since the other's residual does not depend on ω. With ``"circle"`` x and y share one rotating
    pair, both signs of ω are searched and the signed ω is returned (negative: clockwise).

    If the trig features remove less than a fraction `min_gain` of the RSS of the polynomials alone,
    the data show no measurable periodicity and 0.0 is returned, so that a straight path is not
    fitted with a spurious sinusoid.

    Parameters
    ----------
    t : array_like, shape (N,)
        Observation times (s).
    y : array_like, shape (N,) or (N, k)
        Observed coordinates (m); (N, 2) for ``"x"``, ``"y"`` and ``"circle"``.
    degree : int or sequence of int
        Polynomial degree of every column, or one per column.
    omega_min, omega_max : float
        Search range of |ω| (rad/s), 0 < omega_min < omega_max. The grid must resolve the RSS
        minima, which are about π / (t[-1] − t[0]) apart.
    n_grid : int
        Number of grid points (per sign), >= 3.
    min_gain : float
        Fraction of the polynomial RSS the trig features must remove, in [0, 1).
    oscillation : {"both", "x", "y", "circle"}
        Model structure, as in :class:`PathRLS`.

    Returns
    -------
    float
        ω (rad/s), or 0.0 if the data are not measurably periodic.

    Notes
    -----
    ω is only identifiable once the data cover enough of a period: over a short arc a sinusoid is
    nearly a polynomial in time, so for small ω·(t[-1] − t[0]) noise dominates the estimate.
    The RSS of the whole grid is computed at once by projecting out the polynomials (one QR) and
    solving the remaining 2 × 2 (2k × 2k for k ``"both"`` columns) systems, so a call costs
    O(n_grid · N) operations (twice that for ``"circle"``), plus about 40 single-ω evaluations
    for the refinement.
    """
    oscillation = _check_oscillation(oscillation)
    omega_min = _check_real("omega_min", omega_min, lambda v: v > 0, "a finite number > 0")
    omega_max = _check_real("omega_max", omega_max, lambda v: v > omega_min, "a finite number > omega_min")
    n_grid = _check_count("n_grid", n_grid, 3)
    min_gain = _check_real("min_gain", min_gain, lambda v: 0 <= v < 1, "in [0, 1)")
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape[:1] != t.shape or y.ndim > 2:
        raise ValueError(f"t must have shape (N,) and y shape (N,) or (N, k); got {t.shape} and {y.shape}")
    if oscillation != "both" and (y.ndim != 2 or y.shape[1] != 2):
        raise ValueError(f"oscillation {oscillation!r} needs y of shape (N, 2), got {y.shape}")
    y = y.reshape(t.size, -1)
    k = y.shape[1]
    degrees = _check_degree(degree, k)
    if t.size < max(degrees) + 4:
        raise ValueError(f"need at least degree + 4 = {max(degrees) + 4} observations, got {t.size}")
    if not (np.isfinite(t).all() and np.isfinite(y).all()):
        raise ValueError("t and y must be finite")
    s = t - t[0]
    span = float(np.ptp(s))
    if span == 0:
        raise ValueError("observation times must not all be equal")

    maps = np.eye(2 * k).reshape(k, 2, 2 * k) if oscillation == "both" else _OSCILLATION[oscillation]
    used = [j for j in range(k) if np.any(maps[j])]  # columns whose residual depends on ω
    E0, E1 = maps[used, 0], maps[used, 1]  # (k', m) each
    rows = _features(s, [degrees[j] for j in used], 0.0, None, span)  # (N, k', q): block-diagonal
    Q = np.linalg.qr(rows.transpose(1, 0, 2).reshape(-1, rows.shape[-1]))[0]  # (k'N, q), axis-major
    target = y[:, used].T.reshape(-1)
    R0 = (target - Q @ (Q.T @ target)).reshape(len(used), -1)  # polynomial residual, (k', N)
    Q = Q.reshape(len(used), t.size, -1)  # (k', N, q)
    poly_rss = float(np.sum(R0 * R0))
    M00, M11, M01 = E0.T @ E0, E1.T @ E1, E0.T @ E1

    def rss(omegas) -> np.ndarray:
        """RSS of the full model at each ω in `omegas`, shape (G,).

        The trig columns of axis j are T_j = cos ωs ⊗ E0_j + sin ωs ⊗ E1_j; with the polynomials
        projected out (Frisch–Waugh) the normal equations A·coef = b are m × m, with
        A = TᵀT − (QᵀT)ᵀ(QᵀT) and b = TᵀR0. The residual is formed explicitly, not as a difference.
        """
        out = []
        chunk = max(1, 500_000 // t.size)
        for start in range(0, len(omegas), chunk):
            w = np.asarray(omegas[start : start + chunk], dtype=float)[:, None]
            c, sn = np.cos(w * s), np.sin(w * s)  # (G, N)
            Scc, Sss, Scs = (np.sum(u * v, axis=1)[:, None, None] for u, v in ((c, c), (sn, sn), (c, sn)))
            TT = Scc * M00 + Sss * M11 + Scs * (M01 + M01.T)
            QT = np.einsum("jgq,jm->gqm", c @ Q, E0) + np.einsum("jgq,jm->gqm", sn @ Q, E1)  # (G, q, m)
            A = TT - np.einsum("gqi,gqj->gij", QT, QT)
            b = (c @ R0.T) @ E0 + (sn @ R0.T) @ E1  # (G, m)
            ev, V = np.linalg.eigh(A)
            # drop directions that are polynomial up to rounding (ω·span tiny, high degree)
            keep = ev > 1e-20 * np.trace(TT, axis1=1, axis2=2)[:, None] + 1e-300
            Vb = np.einsum("gji,gj->gi", V, b)  # Vᵀb
            coef = np.einsum("gij,gj->gi", V, np.where(keep, Vb / np.where(keep, ev, 1.0), 0.0))
            u0, u1, proj = coef @ E0.T, coef @ E1.T, np.einsum("gqm,gm->gq", QT, coef)
            total = 0.0
            for j in range(len(used)):
                r = R0[j] - c * u0[:, j : j + 1] - sn * u1[:, j : j + 1] + proj @ Q[j].T
                total = total + np.sum(r * r, axis=1)
            out.append(total)
        return np.concatenate(out)

    grid = np.geomspace(omega_min, omega_max, n_grid)
    if oscillation == "circle":
        grid = np.concatenate([grid, -grid])  # clockwise too
    costs = rss(grid)
    i = int(np.argmin(costs))
    sign, j = (1.0, i) if i < n_grid else (-1.0, i - n_grid)
    mags = np.abs(grid[:n_grid])
    lo, hi = mags[max(j - 1, 0)], mags[min(j + 1, n_grid - 1)]

    def f(m: float) -> float:
        return float(rss([sign * m])[0])

    g = (math.sqrt(5) - 1) / 2
    a, b = hi - g * (hi - lo), lo + g * (hi - lo)
    fa, fb = f(a), f(b)
    while hi - lo > 1e-9 * hi:
        if fa < fb:
            hi, b, fb = b, a, fa
            a = hi - g * (hi - lo)
            fa = f(a)
        else:
            lo, a, fa = a, b, fb
            b = lo + g * (hi - lo)
            fb = f(b)
    magnitude, best = min([(mags[j], costs[i]), (a, fa), (b, fb)], key=lambda c: c[1])

    floor = target.size * (1e-9 * max(1.0, float(np.abs(target).max()))) ** 2
    if poly_rss - best <= min_gain * poly_rss + floor:
        return 0.0
    return float(sign * magnitude)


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
    replaying the buffer, so the state equals having known that ω from the start. `converged`
    then also needs the relative change of |ω| at the latest re-estimate to be below `omega_tol`
    (so at least two estimates). A re-estimate costs one :func:`estimate_omega` call plus, if ω
    changed, a replay of all N buffered observations: O(N) each, O(N²/omega_refresh) over a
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
    ):
        self.auto = isinstance(omega, str)
        if self.auto and omega != "auto":
            raise ValueError(f'omega must be a number >= 0 or "auto", got {omega!r}')
        if not self.auto:
            _check_real("omega", omega, lambda v: v >= 0, 'a finite number >= 0 or "auto"')
        self.degree = _check_degree(degree, 2)
        self.oscillation = _check_oscillation(oscillation)
        self._rls_args = dict(
            degree=self.degree, oscillation=self.oscillation, lam=lam, delta=delta, time_scale=time_scale
        )
        PathRLS(omega=0.0, **self._rls_args)  # validates
        self.converge_tol = _check_real("converge_tol", converge_tol, lambda v: v > 0, "a finite number > 0")
        self.min_observations = _check_count("min_observations", min_observations, 1)
        self.horizon = _check_real("horizon", horizon, lambda v: v >= 0, "a finite number >= 0")
        self.converge_count = _check_count("converge_count", converge_count, 1)
        self.omega_auto_min_obs = _check_count("omega_auto_min_obs", omega_auto_min_obs, max(self.degree) + 4)
        lo, hi = omega_bounds
        _check_real("omega_bounds[0]", lo, lambda v: v > 0, "a finite number > 0")
        _check_real("omega_bounds[1]", hi, lambda v: v > lo, "a finite number > omega_bounds[0]")
        self.omega_bounds = (float(lo), float(hi))
        self.omega_refresh = _check_count("omega_refresh", omega_refresh, 1)
        self.omega_tol = _check_real("omega_tol", omega_tol, lambda v: v > 0, "a finite number > 0")
        self.omega_stable = _check_count("omega_stable", omega_stable, 1)
        self.converge_std = (
            None
            if converge_std is None
            else _check_real("converge_std", converge_std, lambda v: v > 0, "a finite number > 0 or None")
        )
        self._omega_given = None if self.auto else float(omega)
        self.reset()

    def reset(self) -> None:
        """Forget all observations (in "auto" mode also the estimated ω)."""
        self._magnitude = self._omega_given  # |ω| in use; None until estimated
        self._omega_change = math.inf  # relative change of |ω| at the latest estimate
        self._omega_streak = 0  # consecutive estimates whose change was below omega_tol
        self._fitters = None if self.auto else self._make_fitters()
        self._best = 0
        self._buffer = []
        self.n = 0
        self.last_t = None
        self._streak = 0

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
        t, x, y = _finite(t=t, x=x, y=y)
        self.n += 1
        self.last_t = t
        if self._fitters is not None:
            self._absorb(t, x, y)
        if not self.auto:
            return
        self._buffer.append((t, x, y))
        due = self.n - self.omega_auto_min_obs
        if due >= 0 and due % self.omega_refresh == 0:
            obs = np.array(self._buffer)
            omega = estimate_omega(obs[:, 0], obs[:, 1:], self.degree, *self.omega_bounds, oscillation=self.oscillation)
            magnitude, old = abs(omega), self._magnitude
            if old is not None:
                top = max(magnitude, old)
                self._omega_change = abs(magnitude - old) / top if top > 0 else 0.0
                self._omega_streak = self._omega_streak + 1 if self._omega_change < self.omega_tol else 0
            if magnitude != old:
                self._magnitude = magnitude
                self._replay()

    def _replay(self) -> None:
        """Rebuild the fitters at the current ω from the buffer. The streak depends only on the last
        `converge_count` changes (it is capped there), so only those are recomputed."""
        self._fitters = self._make_fitters()
        self._best = 0
        self._streak = 0
        tail = len(self._buffer) - self.converge_count
        for i, row in enumerate(self._buffer):
            if i < tail:
                self._step(*row)
            else:
                self._absorb(*row)

    def _step(self, t: float, x: float, y: float) -> None:
        for fitter in self._fitters:
            fitter.update(t, x, y)
        self._best = min(range(len(self._fitters)), key=lambda i: self._fitters[i].cost)

    def _absorb(self, t: float, x: float, y: float) -> None:
        """Absorb one observation and update the streak of small changes of the prediction."""
        grid = t + np.linspace(0.0, self.horizon, self._GRID)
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

    def converged(self) -> bool:
        """True when the prediction over the horizon has settled (see the class docstring)."""
        return (
            self._fitters is not None
            and self.n >= self.min_observations
            and self._streak >= self.converge_count
            and (not self.auto or self._omega_streak >= self.omega_stable)
            and (self.converge_std is None or float(np.max(self.uncertainty(self._grid()))) < self.converge_std)
        )

    def _grid(self) -> np.ndarray:
        return self.last_t + np.linspace(0.0, self.horizon, self._GRID)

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
