"""The hybrid model's feature rows and the argument checks shared by the estimators (pure numpy).

Each axis of a path is a polynomial in τ = s / time_scale (s = t − t₀) plus, where the structure puts it, one
cos/sin pair at ω; `OSCILLATION` says where the pair enters each axis.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

# Where the oscillation enters each axis: axis j's trig features are cos ωs · E[j, 0] + sin ωs · E[j, 1],
# shape (axes, 2, m) per structure. The coefficients follow the polynomial ones: θ = [poly_x, poly_y, osc].
OSCILLATION = {
    "both": np.array([[[1, 0, 0, 0], [0, 1, 0, 0]], [[0, 0, 1, 0], [0, 0, 0, 1]]], dtype=float),
    "x": np.array([[[1, 0], [0, 1]], [[0, 0], [0, 0]]], dtype=float),
    "y": np.array([[[0, 0], [0, 0]], [[1, 0], [0, 1]]], dtype=float),
    "circle": np.array([[[1, 0], [0, -1]], [[0, 1], [1, 0]]], dtype=float),  # x: [cos, −sin], y: [sin, cos]
}
ONE_AXIS = np.eye(2)[None]  # the trig map of HybridRLS


def features(s, degrees, omega: float, maps, time_scale: float) -> np.ndarray:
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


def check_degree(degree, n_axes: int | None = None) -> tuple[int, ...] | int:
    """An int >= 0; with `n_axes`, also a sequence of `n_axes` of them. Returns a tuple for `n_axes`."""
    ok = lambda d: not isinstance(d, bool) and isinstance(d, Integral) and d >= 0  # noqa: E731
    if ok(degree):
        return int(degree) if n_axes is None else (int(degree),) * n_axes
    if n_axes is not None and isinstance(degree, tuple | list) and len(degree) == n_axes and all(map(ok, degree)):
        return tuple(int(d) for d in degree)
    what = "an integer >= 0" + ("" if n_axes is None else f" or a sequence of {n_axes} of them")
    raise ValueError(f"degree must be {what}, got {degree!r}")


def check_oscillation(oscillation) -> str:
    if not isinstance(oscillation, str) or oscillation not in OSCILLATION:
        raise ValueError(f"oscillation must be one of {', '.join(map(repr, OSCILLATION))}; got {oscillation!r}")
    return oscillation


def check_real(name: str, value, ok, requirement: str) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) or not ok(value):
        raise ValueError(f"{name} must be {requirement}, got {value!r}")
    return float(value)


def check_count(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def finite(**values) -> list[float]:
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
