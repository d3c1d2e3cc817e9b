"""dgrasp.cli.app."""
