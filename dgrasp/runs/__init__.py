"""dgrasp.runs."""
