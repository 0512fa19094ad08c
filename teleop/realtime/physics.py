"""The physics worker: steps the simulation on the wall clock and offers the frames to capture.

State n (after n steps of dt) is due at wall time `timebase.wall_of(n * dt)`; the worker
sleeps until the next state is due and then steps in one batch every state that is due, up
to the next control tick (`SimStage.steps_until_event`) and at most `max_batch` steps; a
state that is a frame is offered to capture as it falls due, inside the batch. The simulation
never runs ahead of the wall clock. After each batch the dilation monitor gets the new sample
(teleop.realtime.dilation): a declared dilation is logged at once, and the dilation limit
ends the run with cause "too_slow". A simulation error ends it with "physics_failed".
"""

from __future__ import annotations

import math
import threading

from teleop.realtime.capture import CaptureWorker
from teleop.realtime.dilation import DilationMonitor
from teleop.realtime.errors import InvalidRealtimeOption
from teleop.realtime.events import EventLog
from teleop.realtime.stages import SimStage
from teleop.realtime.timebase import now_s, sleep_until
from teleop.realtime.worker import Worker, WorkerFault

__all__ = ["PhysicsWorker"]


class PhysicsWorker(Worker):
    """Paces `sim` on the wall clock (via the monitor's timebase); offers frames to capture."""

    failure_cause = "physics_failed"

    def __init__(
        self,
        sim: SimStage,
        capture: CaptureWorker,
        monitor: DilationMonitor,
        stop: threading.Event,
        *,
        max_batch: int = 4,
        until_sim_s: float = math.inf,
        done: threading.Event | None = None,
        events: EventLog | None = None,
    ) -> None:
        super().__init__("physics", stop)
        if isinstance(max_batch, bool) or not isinstance(max_batch, int) or max_batch < 1:
            raise InvalidRealtimeOption("max_batch", max_batch, "an integer >= 1")
        self.sim, self.capture, self.monitor = sim, capture, monitor
        self.max_batch = max_batch
        self.until_steps = math.inf if math.isinf(until_sim_s) else round(until_sim_s / sim.dt_s)
        self.done = done or threading.Event()
        self.events = events or EventLog()
        self.steps = 0
        self.batches = 0
        self.busy_s = 0.0
        self.frames_offered = 0

    @property
    def sim_s(self) -> float:
        """Simulated time reached [s] (steps x dt)."""
        return self.steps * self.sim.dt_s

    def _on_frame(self, index: int) -> None:
        self.capture.offer(self.sim.fill, index, self.sim.time_s)
        self.frames_offered += 1

    def loop(self) -> None:
        dt = self.sim.dt_s
        tb = self.monitor.timebase
        while not self.stop.is_set():
            if self.steps >= self.until_steps:
                self.done.set()
                return
            now = now_s()
            due = min(math.floor(tb.sim_of(now) / dt + 1e-9), self.until_steps)
            if self.steps >= due:
                sleep_until(tb.wall_of((self.steps + 1) * dt), self.stop)
                continue
            n = min(due - self.steps, self.sim.steps_until_event(), self.max_batch)
            self.sim.advance(n, self._on_frame)
            self.steps += n
            self.batches += 1
            t1 = now_s()
            self.busy_s += t1 - now
            change = self.monitor.update(t1, self.steps * dt, self.busy_s)
            if change is not None:
                self.events.add(t1, "dilation", change.message())
                if change.reason == "limit":
                    raise WorkerFault("too_slow", change.message())
