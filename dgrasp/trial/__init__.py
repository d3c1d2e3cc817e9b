"""dgrasp.trial.run."""
