"""Errors of the meshcat view and the replay: all are TeleopErrors (one line, exit 2 in the CLI)."""

from __future__ import annotations

from teleop.errors import ConfigError, TeleopError

__all__ = [
    "InvalidViewOption",
    "ReplayFormatError",
    "ReplayNotFound",
    "ViewError",
    "ViewerUnavailable",
]


class ViewError(TeleopError):
    """Root of the view's errors."""


class InvalidViewOption(ViewError, ConfigError):
    """A view option (config field, page option, argument, or a value breaking the loop's
    contract) is out of range: teleop's ConfigError(field, value, valid); `name` = field."""

    def __init__(self, name: str, value: object, valid: object) -> None:
        ConfigError.__init__(self, name, value, valid)
        self.name = name


class ReplayNotFound(ViewError):
    """A run's output folder holds no replay file."""

    def __init__(self, path: str, hint: str) -> None:
        self.path, self.hint = path, hint
        super().__init__(f"no replay at {path}: {hint}")


class ReplayFormatError(ViewError):
    """A replay file that is not one this version writes (missing arrays, wrong shapes)."""

    def __init__(self, path: str, reason: str, expected: tuple[str, ...] = ()) -> None:
        self.path, self.reason, self.expected = path, reason, expected
        extra = f" (expected arrays: {', '.join(expected)})" if expected else ""
        super().__init__(f"{path}: {reason}{extra}")


class ViewerUnavailable(ViewError):
    """The live viewer cannot start (meshcat missing, or its server did not come up)."""

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(f"the meshcat viewer is unavailable: {reason}")
