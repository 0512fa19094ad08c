"""The haptic I/O worker: renders the latest command on each device at the servo rate.

Every I/O tick (the device's servo rate, capped at `rate_max_hz`: a Python thread at 1 kHz
would take the GIL from physics and rendering), for each side: the watchdog picks the cue
(teleop.realtime.watchdog), the device renders it (zero-order hold until the next tick), and a
virtual device's servo is run up to now (`advance_to`, every servo tick since the last call).

A device that raises (a HapticsError such as DeviceNotConnected, or an OSError) is marked
lost: the worker tries to reconnect it every `retry_s` and renders on it again once it is
back (with whatever cue is due then, never a stale one); lost for longer than `timeout_s`,
the run ends with cause "device_lost". Each loss and return is an event.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Callable, Mapping
from typing import NamedTuple

from haptics.command import HapticCommand, Mode
from haptics.device import HapticDevice
from haptics.errors import HapticsError
from haptics.warning import PulseTrain
from teleop.realtime.errors import InvalidRealtimeOption
from teleop.realtime.events import EventLog
from teleop.realtime.frame import CommandSet
from teleop.realtime.mailbox import Mailbox
from teleop.realtime.timebase import now_s, sleep_until
from teleop.realtime.watchdog import select_cue
from teleop.realtime.worker import Worker, WorkerFault

__all__ = ["HapticIoWorker", "Rendered"]

_DEVICE_ERRORS = (HapticsError, OSError)


class Rendered(NamedTuple):
    """One render on a device (kept in a bounded history)."""

    t_s: float  # wall time [s]
    side: str
    mode: str  # Mode value
    amplitude: float  # [-]
    state: str  # watchdog state: fresh | stale | starting | no_estimate
    age_s: float  # exposure age of the estimate behind it [s]
    frame_index: int


class _Link:
    """Connection bookkeeping of one device."""

    def __init__(self, device: HapticDevice, t_s: float) -> None:
        self.device = device
        self.t_connected_s = t_s
        self.lost_since_s: float | None = None
        self.next_retry_s = 0.0
        self.losses = 0
        self.down_s = 0.0


class HapticIoWorker(Worker):
    """Renders the watchdog's cue on every device at the I/O rate."""

    failure_cause = "haptic_io_failed"

    def __init__(
        self,
        devices: Mapping[str, HapticDevice],
        mailbox: Mailbox[CommandSet],
        stop: threading.Event,
        warning: PulseTrain,
        *,
        rate_hz: float,
        stale_after_s: float = 0.5,
        dilation: Callable[[], float] = lambda: 1.0,
        retry_s: float = 0.2,
        timeout_s: float = 5.0,
        events: EventLog | None = None,
        history: int = 4096,
    ) -> None:
        super().__init__("haptic-io", stop)
        for name, v, lo, hi in (
            ("haptic I/O rate_hz", rate_hz, 0.1, 20_000.0),
            ("stale_after_s", stale_after_s, 0.001, 60.0),
            ("device retry_s", retry_s, 0.001, 60.0),
            ("device timeout_s", timeout_s, 0.0, 3600.0),
        ):
            if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi:
                raise InvalidRealtimeOption(name, v, f"a number in [{lo}, {hi}]")
        self.devices = dict(devices)
        self.mailbox = mailbox
        self.warning = warning
        self.period_s = 1.0 / rate_hz
        self.stale_after_s = stale_after_s
        self.dilation = dilation
        self.retry_s, self.timeout_s = retry_s, timeout_s
        self.events = events or EventLog()
        self.history: deque[Rendered] = deque(maxlen=history)
        self.ticks = 0
        self.counts: dict[str, int] = {}
        self.watchdog_trips = 0
        self.stale_after_max_s = stale_after_s  # the largest limit in effect (x dilation)
        self._links: dict[str, _Link] = {}
        self.current: dict[str, HapticCommand] = {}  # the command rendered last, by side
        self._was_fresh = False
        self.t_start_s = 0.0

    def loop(self) -> None:
        self.t_start_s = t_next = now_s()
        self._links = {side: _Link(d, self.t_start_s) for side, d in self.devices.items()}
        while sleep_until(t_next, self.stop):
            now = now_s()
            self.tick(now)
            t_next += self.period_s
            if t_next < now - self.period_s:  # fell behind (starved): do not burst
                t_next = now + self.period_s

    def tick(self, now: float) -> None:
        latest = self.mailbox.read().value
        stale_after = self.stale_after_s * max(self.dilation(), 1.0)
        self.stale_after_max_s = max(self.stale_after_max_s, stale_after)
        self.ticks += 1
        state = ""
        for side, link in self._links.items():
            cue = select_cue(latest, side, now, stale_after, self.warning, self.t_start_s)
            state = cue.state
            self.counts[cue.state] = self.counts.get(cue.state, 0) + 1
            if link.lost_since_s is not None and not self._reconnect(side, link, now):
                continue
            try:
                link.device.render(cue.command)
                self.current[side] = cue.command
                advance = getattr(link.device, "advance_to", None)
                if advance is not None:
                    advance(max(now - link.t_connected_s, getattr(link.device, "t_s", 0.0)))
            except _DEVICE_ERRORS as exc:
                self._lost(side, link, now, exc)
                continue
            self.history.append(
                Rendered(
                    now,
                    side,
                    cue.command.mode.value,
                    cue.command.amplitude,
                    cue.state,
                    cue.age_s,
                    latest.frame_index if latest is not None and cue.state == "fresh" else -1,
                )
            )
        fresh = state == "fresh"
        if state == "stale" and self._was_fresh:
            self.watchdog_trips += 1
            age = now - latest.t_exposure_s if latest is not None else math.nan
            self.events.add(
                now,
                "watchdog",
                f"no fresh estimate for {age * 1e3:.0f} ms (limit {stale_after * 1e3:.0f} ms): "
                "haptic cue switched to the warning",
            )
        elif fresh and not self._was_fresh and self.watchdog_trips:
            self.events.add(now, "watchdog", "fresh estimates again: numeric cue resumed")
        self._was_fresh = fresh

    def _lost(self, side: str, link: _Link, now: float, exc: Exception) -> None:
        link.lost_since_s = now
        link.next_retry_s = now + self.retry_s
        link.losses += 1
        self.events.add(
            now, "device", f"haptic device {side} lost ({type(exc).__name__}: {exc}); retrying"
        )

    def _reconnect(self, side: str, link: _Link, now: float) -> bool:
        lost_since = link.lost_since_s if link.lost_since_s is not None else now
        if now - lost_since > self.timeout_s:
            raise WorkerFault(
                "device_lost",
                f"haptic device {side} did not come back within {self.timeout_s:g} s",
            )
        if now < link.next_retry_s:
            return False
        link.next_retry_s = now + self.retry_s
        try:
            if link.device.is_connected:
                link.device.disconnect()
            link.device.connect()
        except _DEVICE_ERRORS:
            return False
        link.down_s += now - lost_since
        self.events.add(now, "device", f"haptic device {side} back after {now - lost_since:.2f} s")
        link.lost_since_s = None
        link.t_connected_s = now
        return True

    @property
    def device_losses(self) -> dict[str, int]:
        return {side: link.losses for side, link in self._links.items()}

    @property
    def device_down_s(self) -> dict[str, float]:
        out = {}
        for side, link in self._links.items():
            extra = 0.0 if link.lost_since_s is None else now_s() - link.lost_since_s
            out[side] = link.down_s + extra
        return out

    def numeric_ages_s(self) -> list[float]:
        """Exposure ages of every rendered numeric (magnitude) command [s]."""
        return [r.age_s for r in self.history if r.mode == Mode.NUMERIC.value]

    def max_numeric_age_s(self) -> float:
        ages = self.numeric_ages_s()
        return max(ages) if ages else math.nan
