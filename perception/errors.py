"""Errors of the perception package: one root, specific subclasses that keep the offending data."""


class PerceptionError(Exception):
    """Root of every error the perception package raises for bad input, data or checkpoints."""
