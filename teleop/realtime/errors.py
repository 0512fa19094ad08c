"""Errors of the real-time runtime: subclasses of TeleopError that keep the offending data."""

from __future__ import annotations

from teleop.errors import TeleopError

__all__ = ["InvalidRealtimeOption", "RealtimeError", "SpeedProbeError"]


class RealtimeError(TeleopError):
    """Root of the errors the real-time runtime raises for bad input."""


class InvalidRealtimeOption(RealtimeError):
    """A real-time option (a config field or a command-line flag) is out of its valid range."""

    def __init__(self, name: str, value: object, valid: str) -> None:
        self.name, self.value, self.valid = name, value, valid
        super().__init__(f"{name}={value!r} is invalid: valid is {valid}")


class SpeedProbeError(RealtimeError):
    """The speed-index probe scene could not be built or stepped."""

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(f"speed-index probe failed: {reason}")
