"""The capture worker: draws physics snapshots on its own thread and pushes frames to the ring.

The physics thread `offer`s a frame when its state is one of the 60 FPS frames: it takes a
free scene buffer, fills it from the state (for MuJoCo: `mjv_updateScene`, ~15 us) and hands
it over; the capture thread draws the newest handed-over buffer (the GL work releases the
GIL, so it overlaps the next physics steps on the second core), stamps the frame and pushes
it into the ring. Nothing here waits on a slower party:

- no free buffer when a frame is due (the renderer is behind): the frame is `missed`;
- several buffers waiting when the renderer comes back: the newest is drawn, the older ones
  are `superseded` (drop-oldest);
- the ring is full: it overwrites its oldest frame (counted by the ring).

So capture falling behind shows as counts, never as a queue that grows or a physics stall.
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable, Mapping
from typing import Any, Protocol

import numpy as np

from teleop.realtime.errors import InvalidRealtimeOption
from teleop.realtime.frame import CapturedFrame
from teleop.realtime.ring import FrameRing
from teleop.realtime.timebase import now_s
from teleop.realtime.worker import Worker

__all__ = ["CaptureWorker", "SnapshotRenderer"]


class SnapshotRenderer(Protocol):
    """Draws scene snapshots: `fill` on the physics thread, the rest on the capture thread."""

    def new_buffer(self) -> Any: ...

    def open(self) -> None: ...

    def render(self, buffer: Any) -> np.ndarray: ...

    def close(self) -> None: ...


class CaptureWorker(Worker):
    """Renders offered snapshots; counts offered, captured, missed and superseded frames."""

    failure_cause = "capture_failed"

    def __init__(
        self,
        renderer: SnapshotRenderer,
        ring: FrameRing[CapturedFrame],
        stop: threading.Event,
        n_buffers: int = 3,
    ) -> None:
        super().__init__("capture", stop)
        if isinstance(n_buffers, bool) or not isinstance(n_buffers, int) or not 1 <= n_buffers:
            raise InvalidRealtimeOption("capture buffers", n_buffers, "an integer >= 1")
        self.renderer = renderer
        self.ring = ring
        self._free: deque[Any] = deque(renderer.new_buffer() for _ in range(n_buffers))
        self._filled: deque[tuple[Any, int, float, float, Mapping[str, Any]]] = deque()
        self._wake = threading.Event()
        self.opened = threading.Event()
        self.offered = 0  # physics thread only
        self.missed = 0  # physics thread only
        self.captured = 0  # capture thread only
        self.superseded = 0  # capture thread only
        self.render_busy_s = 0.0

    # physics thread ----------------------------------------------------------------------
    def offer(self, fill: Callable[[Any], Mapping[str, Any]], index: int, t_sim_s: float) -> bool:
        """Capture the current state as frame `index` (simulated time t_sim_s [s]): `fill`
        writes the snapshot into the buffer it is given and returns the ground truth. False
        (frame missed) when the renderer holds every buffer."""
        try:
            buffer = self._free.popleft()
        except IndexError:
            self.missed += 1
            return False
        t_exposure_s = now_s()
        try:
            truth = fill(buffer)
        except BaseException:
            self._free.append(buffer)
            raise
        self._filled.append((buffer, index, t_sim_s, t_exposure_s, truth))
        self.offered += 1
        self._wake.set()
        return True

    @property
    def dropped(self) -> int:
        """Frames due but never drawn (missed + superseded)."""
        return self.missed + self.superseded

    # capture thread ----------------------------------------------------------------------
    def _take(self) -> tuple[Any, int, float, float, Mapping[str, Any]] | None:
        items = []
        while True:
            try:
                items.append(self._filled.popleft())
            except IndexError:
                break
        if not items:
            return None
        for old in items[:-1]:
            self.superseded += 1
            self._free.append(old[0])
        return items[-1]

    def loop(self) -> None:
        self.renderer.open()
        self.opened.set()
        while not self.stop.is_set():
            item = self._take()
            if item is None:
                self._wake.clear()
                if not self._filled:
                    self._wake.wait(0.05)
                continue
            buffer, index, t_sim_s, t_exposure_s, truth = item
            t0 = now_s()
            try:
                image = self.renderer.render(buffer)
            finally:
                self._free.append(buffer)
            t_ready_s = now_s()
            self.render_busy_s += t_ready_s - t0
            self.ring.push(CapturedFrame(image, index, t_sim_s, t_exposure_s, t_ready_s, truth))
            self.captured += 1

    def wake(self) -> None:
        self._wake.set()

    def finish(self) -> None:
        self.opened.set()  # a failed open must not leave the runner waiting
        self.renderer.close()
