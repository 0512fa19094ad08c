"""Errors of the robot package: one root, specific subclasses that keep the offending data."""


class RobotError(Exception):
    """Root of every error the robot package raises for bad input or an impossible request."""
