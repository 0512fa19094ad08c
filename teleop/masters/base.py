"""The master-device interface: what a scripted or a real SpaceMouse offers the loop.

A master reports the same state as the pyspacemouse 2.1 driver (`SpaceMouseState`): a time
stamp, six deflections in [-1, 1] in the HID_Z_UP convention (x right, y away from the user,
z up; roll about x, pitch about y, yaw about z, right-handed) and the button flags. The loop
reads it once per control tick (`read(t_s)` with the simulated time); a device samples at
its own rate, so a read returns its latest sample (zero-order hold).

Constructors open nothing: `connect()` / `disconnect()`, or a `with` block.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

from teleop.errors import MasterNotConnected

__all__ = ["AXES", "Master", "MasterState"]

AXES = ("x", "y", "z", "roll", "pitch", "yaw")
"""The six deflection axes, in pyspacemouse's order."""


class MasterState(NamedTuple):
    """One sample: t_s [s] (device clock), deflections [-] in [-1, 1], button flags (0/1)."""

    t_s: float
    x: float
    y: float
    z: float
    roll: float
    pitch: float
    yaw: float
    buttons: tuple[int, ...]

    @property
    def translation(self) -> tuple[float, float, float]:
        """(x, y, z) deflection [-]."""
        return (self.x, self.y, self.z)

    @property
    def rotation(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw) deflection [-]."""
        return (self.roll, self.pitch, self.yaw)

    @classmethod
    def rest(cls, t_s: float = 0.0, n_buttons: int = 0) -> MasterState:
        """The hands-off state: every axis 0, no button pressed."""
        return cls(float(t_s), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, (0,) * n_buttons)


class Master(ABC):
    """A 6-DOF master with buttons. Subclasses implement `_open`, `_close` and `_read`."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._connected = False

    @property
    def connected(self) -> bool:
        return self._connected

    def connect(self) -> None:
        if not self._connected:
            self._open()
            self._connected = True

    def disconnect(self) -> None:
        if self._connected:
            self._close()
            self._connected = False

    def read(self, t_s: float) -> MasterState:
        """The device's latest sample at simulated (or wall) time t_s [s]."""
        if not self._connected:
            raise MasterNotConnected(self.name, "read")
        return self._read(float(t_s))

    def feedback(self, cues: object) -> None:  # noqa: B027 (optional hook)
        """What the console shows the operator after a tick (a scripted trainee reacts to
        it; devices ignore it)."""

    @abstractmethod
    def _open(self) -> None: ...

    @abstractmethod
    def _close(self) -> None: ...

    @abstractmethod
    def _read(self, t_s: float) -> MasterState: ...

    def __enter__(self) -> Master:
        self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.disconnect()
