"""The tolerance of measured joint rates against the datasheet's limits (ratios), shared by the tests that check
trials: see docs/track.md on the peak ratios."""

V_TOL, A_TOL = 1.02, 1.15  # peak joint velocity, acceleration over the limit
