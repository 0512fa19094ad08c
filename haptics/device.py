"""The haptic device interface: what a virtual or a real master device offers.

A concrete device implements the `_`-prefixed hooks; the public methods check the connection
(DeviceNotConnected otherwise) and the inputs (DeviceCommandError), so every backend shares
the same contract. Constructors open nothing: connect()/disconnect(), or a `with` block.
A real Omega 7 backend (the `forcedimension-core` package) would subclass HapticDevice and
import that package inside _open(), so nothing here needs it.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from haptics.bands import as_float
from haptics.command import HapticCommand
from haptics.errors import DeviceAlreadyConnected, DeviceCommandError, DeviceNotConnected
from haptics.warning import PulseTrain

__all__ = ["DeviceState", "HapticDevice", "as_scalar", "as_vector"]


def as_vector(name: str, value: object, n: int, unit: str) -> NDArray[np.float64]:
    """value as a finite float vector of shape (n,), else DeviceCommandError."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        v = np.full(0, np.nan)
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise DeviceCommandError(name, value, f"{n} finite numbers [{unit}]")
    return v


def as_scalar(name: str, value: object, unit: str) -> float:
    """value as a finite float, else DeviceCommandError."""
    v = as_float(value)
    if not math.isfinite(v):
        raise DeviceCommandError(name, value, f"a finite number [{unit}]")
    return v


class DeviceState(NamedTuple):
    """What the device reports: T_base_handle (4x4 pose of the handle in the device base,
    [m]), gripper_angle_rad [rad], buttons (pressed flags)."""

    T_base_handle: NDArray[np.float64]
    gripper_angle_rad: float
    buttons: tuple[bool, ...]


class HapticDevice(ABC):
    """A master haptic device: pose/gripper/buttons in, force/gripper force/vibration out."""

    #: translational force range [N] and gripper force range [N] of the device
    force_max_n: float
    gripper_force_max_n: float

    def __init__(self) -> None:
        self._connected = False

    @property
    def name(self) -> str:
        return type(self).__name__

    @property
    def is_connected(self) -> bool:
        return self._connected

    def connect(self) -> None:
        """Open the device (DeviceAlreadyConnected if it is open)."""
        if self._connected:
            raise DeviceAlreadyConnected(self.name)
        self._open()
        self._connected = True

    def disconnect(self) -> None:
        """Zero the outputs and close the device; a no-op when already closed."""
        if not self._connected:
            return
        try:
            self._send_force(np.zeros(3), 0.0)
            self._vibrate(None)
        finally:
            self._close()
            self._connected = False

    def __enter__(self) -> HapticDevice:
        self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.disconnect()

    def _require(self, operation: str) -> None:
        if not self._connected:
            raise DeviceNotConnected(operation, self.name)

    def read_state(self) -> DeviceState:
        """Pose, gripper angle and buttons now."""
        self._require("read_state")
        return self._read_state()

    def read_pose(self) -> NDArray[np.float64]:
        """T_base_handle: 4x4 pose of the handle in the device base frame [m]."""
        return self.read_state().T_base_handle

    def read_gripper_angle_rad(self) -> float:
        """Gripper opening [rad]."""
        return self.read_state().gripper_angle_rad

    def read_buttons(self) -> tuple[bool, ...]:
        """Pressed flags of the device's buttons."""
        return self.read_state().buttons

    def send_force(self, force_n: ArrayLike, gripper_force_n: float = 0.0) -> None:
        """Command a translational force (3,) [N] and a gripper force [N]; the device holds
        them (zero-order hold) until the next call, saturated to its envelope."""
        self._require("send_force")
        self._send_force(
            as_vector("force_n", force_n, 3, "N"),
            as_scalar("gripper_force_n", gripper_force_n, "N"),
        )

    def vibrate(self, pattern: PulseTrain | None) -> None:
        """Play a vibrotactile pulse train from now on (None stops it)."""
        self._require("vibrate")
        if pattern is not None and not isinstance(pattern, PulseTrain):
            raise DeviceCommandError("pattern", pattern, "a PulseTrain or None")
        self._vibrate(pattern)

    def render(self, command: HapticCommand, direction: ArrayLike = (0.0, 0.0, 1.0)) -> None:
        """Render a HapticCommand: amplitude * force_max_n along the unit `direction` and
        amplitude * gripper_force_max_n on the gripper (the paper maps both the same way),
        and its vibration (the warning pattern, or none)."""
        if not isinstance(command, HapticCommand):
            raise DeviceCommandError("command", command, "a HapticCommand")
        a = as_scalar("amplitude", command.amplitude, "-")
        if not abs(a) <= 1.0:  # a command is unitless: beyond 1 it would exceed the device
            raise DeviceCommandError("amplitude", a, "a finite number in [-1, 1]")
        d = as_vector("direction", direction, 3, "-")
        norm = float(np.linalg.norm(d))
        if not (math.isfinite(norm) and norm > 0.0):
            raise DeviceCommandError("direction", direction, "3 finite numbers, not all zero")
        self.send_force(a * self.force_max_n * d / norm, a * self.gripper_force_max_n)
        self.vibrate(command.vibration)

    @abstractmethod
    def _open(self) -> None: ...

    @abstractmethod
    def _close(self) -> None: ...

    @abstractmethod
    def _read_state(self) -> DeviceState: ...

    @abstractmethod
    def _send_force(self, force_n: NDArray[np.float64], gripper_force_n: float) -> None: ...

    @abstractmethod
    def _vibrate(self, pattern: PulseTrain | None) -> None: ...
