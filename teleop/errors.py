"""Errors of the teleop package: one root, specific subclasses that keep the offending data.

Every message is one line naming the problem and, where there is a choice, the valid ones
(the CLI prints it as is and exits 2).
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = [
    "CheckpointNotFound",
    "ConfigError",
    "MasterNotConnected",
    "MasterUnavailable",
    "OutputNotWritable",
    "RayUnavailable",
    "ScenarioFormatError",
    "TeleopError",
    "UnknownChoice",
    "UnknownScenario",
]


class TeleopError(Exception):
    """Root of every error the teleop package raises for bad input."""

    def __reduce__(self):
        # rebuilt as it is, not by calling __init__ with the message: a process pool's worker
        # (silsim sweep) pickles its error back to the parent, and the subclasses' __init__
        # take the offending data, not the message
        return (type(self).__new__, (type(self),), {**self.__dict__, "args": self.args})


def _choices(valid: Sequence[str]) -> str:
    return ", ".join(str(v) for v in valid)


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


class UnknownChoice(TeleopError):
    """A name that is not one of the valid choices (estimator, trainee profile, mode ...)."""

    def __init__(self, what: str, name: object, valid: Sequence[str]) -> None:
        self.what, self.name, self.valid = what, name, list(valid)
        super().__init__(f"unknown {what} {name!r}: valid are {_choices(self.valid)}")


class UnknownScenario(TeleopError):
    """Neither a shipped scenario name nor an existing .toml file."""

    def __init__(self, name: str, available: Sequence[str]) -> None:
        self.name, self.available = name, list(available)
        super().__init__(
            f"unknown scenario {name!r}: shipped are {_choices(self.available)} "
            "(or give a path to a .toml file)"
        )


class ScenarioFormatError(TeleopError):
    """A scenario file that is not valid TOML, has an unknown or missing key, or a bad value.

    `key` is the dotted path of the offending key ('' for the file as a whole), `valid` the
    keys (or values) allowed there."""

    def __init__(self, source: str, key: str, reason: str, valid: Sequence[str] = ()) -> None:
        self.source, self.key, self.reason, self.valid = source, key, reason, list(valid)
        where = f" at {key!r}" if key else ""
        tail = f"; valid: {_choices(self.valid)}" if self.valid else ""
        super().__init__(f"{source}{where}: {reason}{tail}")


class CheckpointNotFound(TeleopError):
    """The --model checkpoint does not exist or cannot be loaded."""

    def __init__(self, path: str, reason: str = "no such file") -> None:
        self.path, self.reason = path, reason
        super().__init__(f"checkpoint {path!r}: {reason} (give a .pt file from 'silsim train')")


class MasterNotConnected(TeleopError):
    """A master device was read before connect() (or after disconnect())."""

    def __init__(self, name: str, action: str) -> None:
        self.name, self.action = name, action
        super().__init__(f"master {name!r}: {action} needs connect() first")


class MasterUnavailable(TeleopError):
    """The real SpaceMouse backend cannot open a device (package missing, no device)."""

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(f"SpaceMouse unavailable: {reason}")


class OutputNotWritable(TeleopError):
    """--out points somewhere that cannot hold the run's files."""

    def __init__(self, path: str, reason: str) -> None:
        self.path, self.reason = path, reason
        super().__init__(f"--out {path!r}: {reason}")


class RayUnavailable(TeleopError):
    """--ray was asked for but ray is not installed or the address does not answer."""

    def __init__(self, address: str, reason: str) -> None:
        self.address, self.reason = address, reason
        super().__init__(
            f"--ray {address!r}: {reason} (valid: 'auto', a reachable ADDRESS such as "
            "'ray://host:10001', or leave --ray out for the local process pool)"
        )
