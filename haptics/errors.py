"""Errors of the haptics package: one root, specific subclasses that keep the offending data."""


class HapticsError(Exception):
    """Root of every error the haptics package raises for bad input or device misuse."""
