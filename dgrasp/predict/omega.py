"""Estimation of the angular frequency ω of the hybrid model from observations (pure numpy).

ω is only identifiable once the data cover enough of a period: over a short arc a sinusoid is nearly a polynomial in
time, so for small ω·(t[-1] − t[0]) noise dominates the estimate. The RSS of the whole grid is computed at once by
projecting out the polynomials (one QR) and solving the remaining 2 × 2 (2k × 2k for k ``"both"`` columns) systems,
so a call costs O(n_grid · N) operations (twice that for ``"circle"``), plus 86 evaluations in 6 calls for the
refinement.
"""

from __future__ import annotations

import numpy as np

from dgrasp.predict.features import OSCILLATION, check_count, check_degree, check_oscillation, check_real, features

__all__ = ["estimate_omega"]

REFINE_POINTS = 17  # per round of the refinement between the best grid point's neighbours
REFINE_ROUNDS = 5  # each narrows the bracket 8-fold: 5 rounds take ±2.7 % (the grid's step) to ±1e-6 relative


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
    """Estimate the angular frequency ω of the model of :class:`~dgrasp.predict.rls.PathRLS` from observations.

    For each ω on a geometric grid over [omega_min, omega_max] the model (polynomials plus the trig
    features placed as `oscillation` says) is fitted by linear least squares and its residual sum of
    squares (RSS) computed; the best grid point is refined by narrowing grids between its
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
        Search range of |ω| (rad/s), 0 < omega_min < omega_max; the grid must resolve the RSS minima, about
        π / (t[-1] − t[0]) apart.
    n_grid : int
        Number of grid points (per sign), >= 3.
    min_gain : float
        Fraction of the polynomial RSS the trig features must remove, in [0, 1).
    oscillation : {"both", "x", "y", "circle"}
        Model structure, as in :class:`~dgrasp.predict.rls.PathRLS`.

    Returns
    -------
    float
        ω (rad/s), or 0.0 if the data are not measurably periodic.
    """
    oscillation = check_oscillation(oscillation)
    omega_min = check_real("omega_min", omega_min, lambda v: v > 0, "a finite number > 0")
    omega_max = check_real("omega_max", omega_max, lambda v: v > omega_min, "a finite number > omega_min")
    n_grid = check_count("n_grid", n_grid, 3)
    min_gain = check_real("min_gain", min_gain, lambda v: 0 <= v < 1, "in [0, 1)")
    t, y, degrees = _observations(t, y, degree, oscillation)
    rss = _TrigResidual(t, y, degrees, oscillation)
    omega, best = _search(rss, omega_min, omega_max, n_grid, both_signs=oscillation == "circle")
    if rss.poly_rss - best <= min_gain * rss.poly_rss + rss.floor:
        return 0.0
    return omega


def _search(rss, omega_min: float, omega_max: float, n_grid: int, both_signs: bool) -> tuple[float, float]:
    """The ω (signed when `both_signs`) of least RSS on a geometric grid, refined between its neighbours; and the
    RSS there."""
    grid = np.geomspace(omega_min, omega_max, n_grid)
    if both_signs:
        grid = np.concatenate([grid, -grid])  # clockwise too
    costs = rss(grid)
    i = int(np.argmin(costs))
    sign, j = (1.0, i) if i < n_grid else (-1.0, i - n_grid)
    mags = np.abs(grid[:n_grid])
    lo, hi = mags[max(j - 1, 0)], mags[min(j + 1, n_grid - 1)]
    refined = _refine(lambda m: rss(sign * m), lo, hi)
    magnitude, best = min([(mags[j], costs[i]), *refined], key=lambda c: c[1])
    return float(sign * magnitude), float(best)


def _observations(t, y, degree, oscillation: str) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """Checked observations: t (N,), y (N, k), and one degree per column."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape[:1] != t.shape or y.ndim > 2:
        raise ValueError(f"t must have shape (N,) and y shape (N,) or (N, k); got {t.shape} and {y.shape}")
    if oscillation != "both" and (y.ndim != 2 or y.shape[1] != 2):
        raise ValueError(f"oscillation {oscillation!r} needs y of shape (N, 2), got {y.shape}")
    y = y.reshape(t.size, -1)
    degrees = check_degree(degree, y.shape[1])
    if t.size < max(degrees) + 4:
        raise ValueError(f"need at least degree + 4 = {max(degrees) + 4} observations, got {t.size}")
    if not (np.isfinite(t).all() and np.isfinite(y).all()):
        raise ValueError("t and y must be finite")
    if float(np.ptp(t)) == 0:
        raise ValueError("observation times must not all be equal")
    return t, y, degrees


class _TrigResidual:
    """RSS of the full model (polynomials + trig pair at ω) as a function of ω, for fixed observations.

    The polynomials are projected out once (QR; Frisch–Waugh), so each ω needs only an m × m solve.
    """

    def __init__(self, t: np.ndarray, y: np.ndarray, degrees: tuple[int, ...], oscillation: str):
        k = y.shape[1]
        self.s = t - t[0]
        maps = np.eye(2 * k).reshape(k, 2, 2 * k) if oscillation == "both" else OSCILLATION[oscillation]
        self.used = [j for j in range(k) if np.any(maps[j])]  # columns whose residual depends on ω
        self.E0, self.E1 = maps[self.used, 0], maps[self.used, 1]  # (k', m) each
        span = float(np.ptp(self.s))
        rows = features(self.s, [degrees[j] for j in self.used], 0.0, None, span)  # (N, k', q): block-diagonal
        Q = np.linalg.qr(rows.transpose(1, 0, 2).reshape(-1, rows.shape[-1]))[0]  # (k'N, q), axis-major
        target = y[:, self.used].T.reshape(-1)
        self.R0 = (target - Q @ (Q.T @ target)).reshape(len(self.used), -1)  # polynomial residual, (k', N)
        self.Q = Q.reshape(len(self.used), t.size, -1)  # (k', N, q)
        self.poly_rss = float(np.sum(self.R0 * self.R0))
        self.floor = target.size * (1e-9 * max(1.0, float(np.abs(target).max()))) ** 2  # rounding level
        E0, E1 = self.E0, self.E1
        self.M00, self.M11, self.M01 = E0.T @ E0, E1.T @ E1, E0.T @ E1

    def __call__(self, omegas) -> np.ndarray:
        """RSS at each ω in `omegas`, shape (G,), evaluated in chunks that bound memory."""
        chunk = max(1, 500_000 // self.s.size)
        return np.concatenate(
            [self._chunk(np.asarray(omegas[i : i + chunk], dtype=float)) for i in range(0, len(omegas), chunk)]
        )

    def _chunk(self, w: np.ndarray) -> np.ndarray:
        """The trig columns of axis j are T_j = cos ωs ⊗ E0_j + sin ωs ⊗ E1_j; the normal equations A·coef = b
        are m × m, with A = TᵀT − (QᵀT)ᵀ(QᵀT) and b = TᵀR0. The residual is formed explicitly, not as a
        difference."""
        E0, E1, Q, R0 = self.E0, self.E1, self.Q, self.R0
        c, sn = np.cos(w[:, None] * self.s), np.sin(w[:, None] * self.s)  # (G, N)
        Scc, Sss, Scs = (np.sum(u * v, axis=1)[:, None, None] for u, v in ((c, c), (sn, sn), (c, sn)))
        TT = Scc * self.M00 + Sss * self.M11 + Scs * (self.M01 + self.M01.T)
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
        for j in range(len(self.used)):
            r = R0[j] - c * u0[:, j : j + 1] - sn * u1[:, j : j + 1] + proj @ Q[j].T
            total = total + np.sum(r * r, axis=1)
        return total


def _refine(f, lo: float, hi: float) -> list[tuple[float, float]]:
    """The minimum of f (vectorised: an array of ω → an array of costs) on [lo, hi]: REFINE_ROUNDS rounds of a
    REFINE_POINTS grid, each narrowed to the best point's neighbours (÷ (REFINE_POINTS − 1) / 2 a round), then the
    vertex of the parabola through the last best three. Returns the candidates (x, f(x)): the last grid's best and
    the vertex. One evaluation call per round instead of one per golden-section step (40 of them)."""
    for _ in range(REFINE_ROUNDS):
        xs = np.linspace(lo, hi, REFINE_POINTS)
        fs = f(xs)
        i = int(np.argmin(fs))
        lo, hi = xs[max(i - 1, 0)], xs[min(i + 1, REFINE_POINTS - 1)]
    best = (float(xs[i]), float(fs[i]))
    if not 0 < i < REFINE_POINTS - 1:
        return [best]
    (x0, x1, x2), (f0, f1, f2) = xs[i - 1 : i + 2], fs[i - 1 : i + 2]
    curvature = (f2 - 2 * f1 + f0) / (x1 - x0) ** 2
    if not curvature > 0:
        return [best]
    vertex = float(np.clip(x1 - (f2 - f0) / (2 * (x1 - x0) * curvature), x0, x2))
    return [best, (vertex, float(f(np.array([vertex]))[0]))]
