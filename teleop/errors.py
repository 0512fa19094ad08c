"""Errors of the teleop package: one root, specific subclasses that keep the offending data."""

from __future__ import annotations

__all__ = ["ConfigError", "TeleopError"]


class TeleopError(Exception):
    """Root of every error the teleop package raises for bad input."""


class ConfigError(TeleopError):
    """A configuration field, scenario entry or argument holds an invalid value: `field`,
    `value`, and `valid` (the valid range as text, or the list of valid choices), as in every
    silsim package."""

    def __init__(self, field: str, value: object, valid: object) -> None:
        if isinstance(valid, (set, frozenset, list, tuple)):
            valid = list(valid)
        self.field, self.value, self.valid = field, value, valid
        shown = ", ".join(map(str, valid)) if isinstance(valid, list) else valid
        super().__init__(f"{field}={value!r} is invalid; valid: {shown}")
