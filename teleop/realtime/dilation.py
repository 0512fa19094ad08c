"""When the machine cannot hold real time: declare a measured time dilation, never drift.

The physics worker reports after every batch of steps: the wall time, the simulated time
reached and its cumulative busy time (time spent working, not sleeping). The monitor keeps a
sliding window of those samples and decides:

- too slow: the state is more than `lag_limit_s` behind its due wall time and the window's
  rate (simulated / wall seconds) is below 1 / dilation (not catching up). The new dilation is
  `headroom` x the measured wall seconds per simulated second over the window (so the
  declared pace can be held), and the timebase is re-anchored at the current state: the
  lag is declared, not carried.
- room again: for `relax_after_s` the physics was busy for less than `relax_busy` of the
  wall time. The dilation drops to max(1, dilation x busy / relax_target_busy) (the pace
  at which it would be busy `relax_target_busy` of the time), by at most a quarter per
  step and only when that is at least 10 % lower. On a shared machine "busy" misses the
  time the thread waited for a core, so a lowered dilation can prove too low: each time
  that happens (too slow again within 2 x relax_after_s of a relax) the wait before the
  next relax doubles.

Every change is returned as a DilationChange (the worker logs it to stderr at once). The
dilation never exceeds `max_dilation`; reaching it is reported as `too_slow` (the run ends).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

from teleop.realtime.errors import InvalidRealtimeOption
from teleop.realtime.timebase import Timebase

__all__ = ["DilationChange", "DilationMonitor", "DilationPolicy"]


@dataclass(frozen=True)
class DilationPolicy:
    """lag_limit_s [s]: how far behind its schedule physics may fall before a dilation is
    declared. window_s [s]: wall time over which the rate is measured. headroom [-]:
    margin on the measured rate. relax_busy [-], relax_after_s [s]: when the dilation is
    lowered again; relax_target_busy [-]: the busy fraction the lowered dilation aims at.
    max_dilation [-]: beyond this the run ends (too_slow)."""

    lag_limit_s: float = 0.1
    window_s: float = 1.0
    headroom: float = 1.15
    relax_busy: float = 0.5
    relax_after_s: float = 5.0
    relax_target_busy: float = 0.75
    max_dilation: float = 20.0

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("lag_limit_s", 0.001, 60.0),
            ("window_s", 0.05, 600.0),
            ("headroom", 1.0, 3.0),
            ("relax_busy", 0.0, 1.0),
            ("relax_after_s", 0.1, 3600.0),
            ("relax_target_busy", 0.1, 1.0),
            ("max_dilation", 1.0, 1000.0),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi:
                raise InvalidRealtimeOption(f"dilation.{name}", v, f"a number in [{lo}, {hi}]")


class DilationChange(NamedTuple):
    t_wall_s: float  # when it was declared [s]
    t_sim_s: float  # at which simulated time [s]
    old: float  # dilation before [-]
    new: float  # dilation after [-]
    measured_rate: float  # simulated / wall seconds over the window (too slow) [-]
    busy: float  # physics busy fraction over the window [-]
    reason: str  # "too_slow" | "relaxed" | "limit"

    def message(self) -> str:
        if self.reason == "relaxed":
            return (
                f"physics keeps up again (busy {self.busy:.0%}): time dilation lowered "
                f"{self.old:.2f} -> {self.new:.2f}"
            )
        limit = " (the limit: ending the run)" if self.reason == "limit" else ""
        return (
            f"this machine cannot hold real time: physics ran at {self.measured_rate:.2f}x "
            f"(busy {self.busy:.0%}); running on with a declared time dilation "
            f"{self.old:.2f} -> {self.new:.2f} (1 s simulated per {self.new:.2f} s wall){limit}"
        )


class DilationMonitor:
    """Fed by the physics worker; changes the timebase's dilation when needed."""

    def __init__(self, timebase: Timebase, policy: DilationPolicy | None = None) -> None:
        self.timebase = timebase
        self.policy = policy or DilationPolicy()
        self._window: deque[tuple[float, float, float]] = deque()
        self._last_change_s = -math.inf
        self._relax_since_s: float | None = None
        self._relax_after_s = self.policy.relax_after_s
        self._last_relax_s = -math.inf
        self.changes: list[DilationChange] = []
        self.max_lag_s = 0.0
        self._busy_s = 0.0

    def lag_s(self, t_wall_s: float, t_sim_s: float) -> float:
        """How far the state at t_sim_s [s] is behind its due time at t_wall_s [s] [s]."""
        return t_wall_s - self.timebase.wall_of(t_sim_s)

    def update(self, t_wall_s: float, t_sim_s: float, busy_s: float) -> DilationChange | None:
        """One sample: wall time [s], simulated time reached [s], cumulative busy time [s]."""
        p = self.policy
        w = self._window
        self._busy_s = busy_s
        w.append((t_wall_s, t_sim_s, busy_s))
        while len(w) > 2 and t_wall_s - w[1][0] >= p.window_s:
            w.popleft()
        lag = self.lag_s(t_wall_s, t_sim_s)
        self.max_lag_s = max(self.max_lag_s, lag)
        span = t_wall_s - w[0][0]
        if span < 0.5 * p.window_s or t_wall_s - self._last_change_s < p.window_s:
            return None
        rate = (t_sim_s - w[0][1]) / span
        busy = min(max((busy_s - w[0][2]) / span, 0.0), 1.0)
        d = self.timebase.dilation
        if lag > p.lag_limit_s and rate * d < 1.0:
            self._relax_since_s = None
            if t_wall_s - self._last_relax_s < 2.0 * self._relax_after_s:
                self._relax_after_s *= 2.0  # the last relax went too far: wait longer next time
            new = min(max(p.headroom / max(rate, 1e-9), d * 1.05), p.max_dilation)
            reason = "limit" if new >= p.max_dilation else "too_slow"
            return self._declare(t_wall_s, t_sim_s, d, new, rate, busy, reason)
        if d > 1.0 and busy < p.relax_busy and lag < 0.5 * p.lag_limit_s:
            if self._relax_since_s is None:
                self._relax_since_s = t_wall_s
            elif t_wall_s - self._relax_since_s >= self._relax_after_s:
                self._relax_since_s = None
                new = max(1.0, 0.75 * d, d * busy / p.relax_target_busy)
                if new < d / 1.1:
                    self._last_relax_s = t_wall_s
                    return self._declare(t_wall_s, t_sim_s, d, new, rate, busy, "relaxed")
        else:
            self._relax_since_s = None
        return None

    def _declare(
        self,
        t_wall_s: float,
        t_sim_s: float,
        old: float,
        new: float,
        rate: float,
        busy: float,
        reason: str,
    ) -> DilationChange:
        self.timebase.declare(new, t_sim_s, t_wall_s)
        self._last_change_s = t_wall_s
        self._window.clear()
        self._window.append((t_wall_s, t_sim_s, self._busy_s))  # measure from the new anchor
        change = DilationChange(t_wall_s, t_sim_s, old, new, rate, busy, reason)
        self.changes.append(change)
        return change
