"""dgrasp.planning."""
