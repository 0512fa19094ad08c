"""Wall clock and the map between simulated and wall time, with a declared time dilation.

`wall = anchor_wall_s + dilation * (t_sim - anchor_sim_s)`: at dilation 1 the simulation runs
in real time; at 1.5 each simulated second takes 1.5 s of wall time. The physics worker alone
changes the dilation (`declare`), re-anchoring at the current state so that the map stays
continuous; the three numbers are swapped as one tuple, so readers on other threads always
see a consistent map. Wall times are `time.perf_counter()` seconds.
"""

from __future__ import annotations

import threading
import time
from typing import NamedTuple

from teleop.realtime.errors import InvalidRealtimeOption

__all__ = ["Anchor", "Timebase", "now_s", "sleep_until"]


def now_s() -> float:
    """Wall clock [s] (perf_counter: monotonic, sub-microsecond resolution)."""
    return time.perf_counter()


def sleep_until(t_wall_s: float, stop: threading.Event, max_sleep_s: float = 0.1) -> bool:
    """Sleep until wall time t_wall_s [s], at most max_sleep_s per wait so a stop is seen
    promptly; returns False when `stop` was set (then it returns at once)."""
    while True:
        left = t_wall_s - now_s()
        if left <= 0.0:
            return not stop.is_set()
        if stop.wait(min(left, max_sleep_s)):
            return False


class Anchor(NamedTuple):
    wall_s: float  # wall time of the anchor [s]
    sim_s: float  # simulated time of the anchor [s]
    dilation: float  # wall seconds per simulated second [-]


class Timebase:
    """Simulated <-> wall time. `dilation` >= 1 once the machine is declared too slow."""

    def __init__(self, wall0_s: float, sim0_s: float = 0.0, dilation: float = 1.0) -> None:
        self._anchor = Anchor(float(wall0_s), float(sim0_s), self._checked(dilation))

    @staticmethod
    def _checked(dilation: float) -> float:
        if not (isinstance(dilation, int | float) and 0.0 < dilation <= 1000.0):
            raise InvalidRealtimeOption("dilation", dilation, "a number in (0, 1000]")
        return float(dilation)

    @property
    def anchor(self) -> Anchor:
        return self._anchor

    @property
    def dilation(self) -> float:
        return self._anchor.dilation

    def wall_of(self, t_sim_s: float) -> float:
        """Wall time [s] at which simulated time t_sim_s [s] is due."""
        a = self._anchor
        return a.wall_s + a.dilation * (t_sim_s - a.sim_s)

    def sim_of(self, t_wall_s: float) -> float:
        """Simulated time [s] due at wall time t_wall_s [s]."""
        a = self._anchor
        return a.sim_s + (t_wall_s - a.wall_s) / a.dilation

    def declare(self, dilation: float, t_sim_s: float, t_wall_s: float) -> None:
        """From now on run at `dilation`, with simulated time t_sim_s due at t_wall_s."""
        self._anchor = Anchor(float(t_wall_s), float(t_sim_s), self._checked(dilation))
