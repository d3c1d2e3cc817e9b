"""dgrasp.planning.plans."""
