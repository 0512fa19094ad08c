"""A real 3Dconnexion SpaceMouse through pyspacemouse 2.1 (optional extra `silsim[teleop]`).

pyspacemouse is imported in `connect()`, so nothing else needs it. The device is opened with
`axis_convention=AxisConvention.HID_Z_UP` (x right, y away from the user, z up, right-handed
rotations: the same convention the scripted master and the mapping use; the package's
default LEGACY convention swaps roll and pitch). pyspacemouse has no dead zone: the mapping
applies one. `read()` is non-blocking and returns the latest report, stamped with the
device clock (pyspacemouse's `t`, seconds since the program started).
"""

from __future__ import annotations

import importlib

from teleop.errors import MasterUnavailable
from teleop.masters.base import Master, MasterState

__all__ = ["SpaceMouse"]


class SpaceMouse(Master):
    """One physical SpaceMouse (`device`: pyspacemouse's device name, None = the first
    found; `device_index`: which of several identical ones)."""

    def __init__(self, name: str, device: str | None = None, device_index: int = 0) -> None:
        super().__init__(name)
        self.device, self.device_index = device, int(device_index)
        self._dev = None

    def _open(self) -> None:
        try:
            psm = importlib.import_module("pyspacemouse")
        except ImportError:
            raise MasterUnavailable(
                "pyspacemouse is not installed (pip install 'silsim[teleop]')"
            ) from None
        try:
            self._dev = psm.open(
                device=self.device,
                device_index=self.device_index,
                nonblocking=True,
                axis_convention=psm.AxisConvention.HID_Z_UP,
            )
        except (RuntimeError, ValueError, OSError) as exc:
            raise MasterUnavailable(str(exc)) from None

    def _close(self) -> None:
        if self._dev is not None:
            self._dev.close()
            self._dev = None

    def _read(self, t_s: float) -> MasterState:
        s = self._dev.read()
        return MasterState(
            float(s.t),
            float(s.x),
            float(s.y),
            float(s.z),
            float(s.roll),
            float(s.pitch),
            float(s.yaw),
            tuple(int(b) for b in s.buttons),
        )
