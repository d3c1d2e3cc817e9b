"""dgrasp.report.readme."""
