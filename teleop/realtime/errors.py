"""Errors of the real-time runtime: subclasses of TeleopError that keep the offending data."""

from __future__ import annotations

from teleop.errors import ConfigError, TeleopError

__all__ = ["InvalidRealtimeOption", "RealtimeError", "SpeedProbeError"]


class RealtimeError(TeleopError):
    """Root of the errors the real-time runtime raises for bad input."""


class InvalidRealtimeOption(ConfigError, RealtimeError):
    """A real-time option (a config field or a command-line flag) is out of its valid range:
    the package's ConfigError(field, value, valid); `name` is the field."""

    def __init__(self, name: str, value: object, valid: object) -> None:
        super().__init__(name, value, valid)
        self.name = name


class SpeedProbeError(RealtimeError):
    """The speed-index probe scene could not be built or stepped."""

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(f"speed-index probe failed: {reason}")
