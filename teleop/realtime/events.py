"""The run's event log: dilation declared, watchdog fired, device lost/back, faults, the end.

Workers append from their own threads (list.append is atomic); `echo` writes each event to
stderr at once (the user learns that the machine cannot hold real time when it happens).
"""

from __future__ import annotations

import sys
from typing import NamedTuple, TextIO

__all__ = ["Event", "EventLog"]


class Event(NamedTuple):
    t_wall_s: float  # since the start of the run [s]
    kind: str  # "dilation", "watchdog", "device", "fault", "stop", ...
    message: str


class EventLog:
    """Thread-safe append-only event list with an optional stderr echo."""

    def __init__(
        self,
        t0_s: float = 0.0,
        echo: TextIO | None = None,
        prefix: str = "realtime",
        max_events: int = 10_000,
    ) -> None:
        self.t0_s = t0_s
        self.echo = echo
        self.prefix = prefix
        self.max_events = max_events
        self.events: list[Event] = []
        self.suppressed = 0

    @classmethod
    def to_stderr(cls, t0_s: float = 0.0, prefix: str = "realtime") -> EventLog:
        return cls(t0_s, sys.stderr, prefix)

    def add(self, t_wall_s: float, kind: str, message: str) -> None:
        """Record an event at wall time t_wall_s [s] (perf_counter); bounded in count."""
        if len(self.events) >= self.max_events:
            self.suppressed += 1
            return
        event = Event(t_wall_s - self.t0_s, kind, message)
        self.events.append(event)
        if self.echo is not None:
            try:
                print(f"{self.prefix}: [{event.t_wall_s:7.2f} s] {message}", file=self.echo)
                self.echo.flush()
            except (OSError, ValueError):  # a closed stderr must not stop a worker
                self.echo = None

    def of_kind(self, kind: str) -> list[Event]:
        return [e for e in self.events if e.kind == kind]
