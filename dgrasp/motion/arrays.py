"""Small numpy helpers for functions of time that take a scalar or an array (pure numpy).

A carrier or base is updated every physics step with one time; the same functions take arrays of times for
predictions and plots. A 0-d array's arithmetic costs several times a numpy scalar's, with the same results, and
np.clip's Python wrapper costs more than the two ufuncs it calls.
"""

from __future__ import annotations

import numpy as np


def times(t):
    """Times (s) as float64: a scalar stays a numpy scalar, anything else becomes an array."""
    return np.float64(t) if isinstance(t, float | int | np.floating) else np.asarray(t, dtype=float)


def clip(x, lo, hi):
    """np.clip(x, lo, hi)'s result (for x without NaN; where x is ±0 at a bound of 0 the zero's sign may differ,
    which no sum or product that follows can tell), for scalars without np.clip's overhead."""
    return np.minimum(np.maximum(x, lo), hi)
