"""The figures of one real-time run (what summary.json and `silsim bench latency` report)."""

from __future__ import annotations

import math
import sys
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from teleop.realtime.dilation import DilationChange
from teleop.realtime.events import Event
from teleop.realtime.records import STAGES, Percentiles

__all__ = ["CLEAN_ENDS", "FrameCounts", "RealtimeResult", "WindowStats", "clean", "exit_status"]


@dataclass(frozen=True)
class FrameCounts:
    """due: frames the physics reached (offered + missed); captured: drawn and pushed;
    missed: due while capture held every buffer; superseded: handed over but replaced by a
    newer one before drawing; ring_dropped: overwritten in the ring before inference took
    them; skipped: taken by inference but not one of every Nth; inferred: estimated;
    in_flight: handed to capture but not drawn when the run stopped (not a drop).
    due = captured + missed + superseded + in_flight."""

    due: int
    captured: int
    missed: int
    superseded: int
    ring_dropped: int
    skipped: int
    inferred: int
    in_flight: int = 0

    @property
    def dropped(self) -> int:
        """Frames lost on the way (missed + superseded + ring_dropped)."""
        return self.missed + self.superseded + self.ring_dropped

    @property
    def dropped_fraction(self) -> float:
        return self.dropped / self.due if self.due else 0.0


@dataclass(frozen=True)
class WindowStats:
    """One window of a long run: t_end_s since the start [s], RSS [bytes], the latency p95
    of the frames inferred in it [ms], frames due and dropped in it."""

    t_end_s: float
    rss_bytes: int
    latency_p95_ms: float
    latency_median_ms: float
    inferred: int
    frames_due: int
    frames_dropped: int
    dilation: float


CLEAN_ENDS = ("completed", "interrupted")
"""Causes of a run that ended as asked (the others are faults)."""


@dataclass(frozen=True)
class RealtimeResult:
    cause: str  # completed | interrupted | inference_failed | device_lost | physics_failed | ...
    detail: str
    wall_s: float  # wall time the loop ran (start of the clock -> stop) [s]
    sim_s: float  # simulated time reached [s]
    real_time_factor: float  # sim_s / wall_s
    dilation: float  # the declared dilation at the end [-]
    dilation_changes: list[DilationChange]
    max_lag_s: float
    frames: FrameCounts
    capture_hz: float  # frames captured per wall second
    inference_hz: float  # frames inferred per wall second
    latency: Percentiles  # exposure -> command issue
    stages: dict[str, Percentiles]
    cpu_use: float  # process CPU time / wall time [-] (cores busy on average)
    thread_cpu_s: dict[str, float]
    haptic: dict[str, Any]
    faults: dict[str, int]
    events: list[Event]
    stop_s: float  # time from the stop request until every thread ended [s]
    abandoned: list[str]  # threads still running after stop_timeout_s (none expected)
    windows: list[WindowStats] = field(default_factory=list)
    failures: list[dict[str, str]] = field(default_factory=list)

    @property
    def failure(self) -> str:
        """One line saying why the run failed ('' for a clean end: completed or interrupted
        with every thread stopped); a thread that never stopped is a stalled thread, a failure
        whatever the cause says."""
        stalled = (
            f"stalled thread(s) {', '.join(self.abandoned)}: still running "
            f"{self.stop_s:.1f} s after the stop (the run's figures stop where it stalled)"
            if self.abandoned
            else ""
        )
        if self.cause not in CLEAN_ENDS:
            return f"{self.cause}: {self.detail}" + (f"; {stalled}" if stalled else "")
        return stalled

    @property
    def held_real_time(self) -> bool:
        """False when a time dilation had to be declared at any point of the run."""
        return not any(c.reason != "relaxed" for c in self.dilation_changes)

    @property
    def stage_median_sum_ms(self) -> float:
        vals = [self.stages[s].median_ms for s in STAGES if s in self.stages]
        return float(sum(vals)) if vals and all(math.isfinite(v) for v in vals) else math.nan

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (NaN becomes None)."""
        d = asdict(self)
        d["frames"]["dropped"] = self.frames.dropped
        d["frames"]["dropped_fraction"] = self.frames.dropped_fraction
        d["latency"] = self.latency._asdict()
        d["stages"] = {k: v._asdict() for k, v in self.stages.items()}
        d["stage_median_sum_ms"] = self.stage_median_sum_ms
        d["held_real_time"] = self.held_real_time
        d["dilation_changes"] = [c._asdict() for c in self.dilation_changes]
        d["events"] = [e._asdict() for e in self.events]
        return clean(d)


def clean(x: Any) -> Any:
    """NaN/inf -> None, tuples -> lists, numpy scalars -> Python, keys -> str (JSON-ready)."""
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {str(k): clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [clean(v) for v in x]
    return x


def exit_status(result: RealtimeResult, command: str) -> int:
    """A live command's exit status: 0 for a clean end, else 1 with the failure on stderr (a
    fault or a stalled thread must not read as a benchmark that finished)."""
    failure = result.failure
    if not failure:
        return 0
    print(f"{command}: {failure}", file=sys.stderr)
    return 1
