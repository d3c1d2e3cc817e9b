"""dgrasp.tpose."""
