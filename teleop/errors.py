"""Errors of the teleop package: one root, specific subclasses that keep the offending data."""


class TeleopError(Exception):
    """Root of every error the teleop package raises for bad input."""
