"""Binomial intervals for success rates (the same Wilson score interval summary.csv records)."""

from __future__ import annotations

import math

Z95 = 1.959964  # two-sided 95 % normal quantile


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval (low, high) of successes/n; (nan, nan) for n = 0."""
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    den = 1 + z**2 / n
    centre = (p + z**2 / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def trials_to_exceed(rate: float, z: float = Z95) -> int:
    """The fewest trials, all successful, whose Wilson lower bound is above `rate` (0 ≤ rate < 1).

    With n of n successes the lower bound is n / (n + z²), so n > rate·z² / (1 − rate).
    """
    if not 0 <= rate < 1:
        raise ValueError(f"rate {rate}: expected 0 <= rate < 1")
    n = max(1, math.floor(rate * z**2 / (1 - rate)) + 1)
    while wilson_interval(n, n, z)[0] <= rate:  # guard the boundary against rounding
        n += 1
    return n
