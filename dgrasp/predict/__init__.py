"""Path prediction (pure numpy): the paper's RLS estimators, ω estimation, and the predictor with its convergence
test. `rls` holds the update equations, `omega` the frequency search, `predictor` the policy around them.

May import: motion, spec, and dgrasp's shared modules.
"""

from dgrasp.predict.omega import estimate_omega
from dgrasp.predict.predictor import PathPredictor
from dgrasp.predict.rls import RLS, HybridRLS, PathRLS

__all__ = ["RLS", "HybridRLS", "PathPredictor", "PathRLS", "estimate_omega"]
