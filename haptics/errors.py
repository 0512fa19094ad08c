"""Errors of the haptics package: one root, specific subclasses that keep the offending data."""

from __future__ import annotations

from collections.abc import Sequence


class HapticsError(Exception):
    """Root of every error the haptics package raises for bad input or device misuse."""

    def __reduce__(self):
        # rebuilt as it is, not by calling __init__ with the message: a process pool's worker
        # (silsim sweep) pickles its error back to the parent, and the subclasses' __init__
        # take the offending data, not the message
        return (type(self).__new__, (type(self),), {**self.__dict__, "args": self.args})


class ConfigError(HapticsError):
    """A configuration field holds an invalid value: `field`, `value`, and `valid` (the valid
    range as text, or the list of valid choices), as in every silsim package."""

    def __init__(self, field: str, value: object, valid: object) -> None:
        if isinstance(valid, (set, frozenset, list, tuple)):
            valid = list(valid)
        self.field, self.value, self.valid = field, value, valid
        shown = ", ".join(map(str, valid)) if isinstance(valid, list) else valid
        super().__init__(f"{field}={value!r} is invalid; valid: {shown}")


class InvalidForce(HapticsError, ValueError):
    """A force that has no band: NaN/inf, or not a number (a ValueError too, as before)."""

    def __init__(self, value: object, what: str) -> None:
        self.value = value
        super().__init__(f"force_n={value!r}: {what} (valid: finite forces [N])")


class PresetNotFound(HapticsError):
    """A preset name that is neither a shipped preset nor an existing TOML file."""

    def __init__(self, name: str, available: Sequence[str]) -> None:
        self.name = name
        self.available = list(available)
        super().__init__(
            f"preset {name!r} not found: available presets are {self.available} "
            "(or give a path to a .toml file)"
        )


class PresetFormatError(HapticsError):
    """A preset file that is not valid TOML, or whose sections hold unknown keys."""

    def __init__(
        self, source: str, reason: str, unknown: Sequence[str] = (), valid: Sequence[str] = ()
    ) -> None:
        self.source = source
        self.reason = reason
        self.unknown = list(unknown)
        self.valid = list(valid)
        extra = f"; valid keys are {self.valid}" if self.valid else ""
        super().__init__(f"preset {source}: {reason}{extra}")


class DeviceNotConnected(HapticsError):
    """A device operation was attempted while the device is disconnected."""

    def __init__(self, operation: str, device: str) -> None:
        self.operation = operation
        self.device = device
        super().__init__(f"{device}.{operation}() needs a connected device: call connect() first")


class DeviceAlreadyConnected(HapticsError):
    """connect() on a device that is already connected."""

    def __init__(self, device: str) -> None:
        self.device = device
        super().__init__(f"{device} is already connected: disconnect() before connecting again")


class DeviceCommandError(HapticsError):
    """A device command with the wrong shape or a non-finite value."""

    def __init__(self, name: str, value: object, expected: str) -> None:
        self.name = name
        self.value = value
        self.expected = expected
        super().__init__(f"{name}={value!r} is invalid: expected {expected}")


class SimTimeError(HapticsError):
    """A simulated device was asked to go back in time."""

    def __init__(self, t_s: float, now_s: float) -> None:
        self.t_s = t_s
        self.now_s = now_s
        super().__init__(
            f"cannot advance to t_s={t_s!r}: the device clock is at {now_s!r} s "
            "(valid: a finite time >= the current time)"
        )
