"""A single-producer / single-consumer ring buffer that never blocks its producer.

Capture (the producer) pushes every frame; inference (the consumer) pops them. When the
consumer falls behind by more than `depth` items, the oldest are overwritten (drop-oldest)
and counted as dropped. Lock-free: each slot holds one `(sequence, item)` tuple, written by
one reference store; the producer alone writes `_written`, the consumer alone writes `_read`
and the drop count. A reader that finds its slot overwritten (sequence ahead of what it
expected) skips forward and counts the skipped items as dropped.

Counts: `produced` = delivered + dropped + queued at every quiescent moment (exact once the
producer has stopped); at most `depth` items are ever held. `wait(timeout_s)` lets the
consumer sleep until something arrives; `push` wakes it with an Event.set, which never waits
on the consumer's progress.
"""

from __future__ import annotations

import threading
from typing import Generic, TypeVar

from teleop.realtime.errors import InvalidRealtimeOption

__all__ = ["FrameRing"]

T = TypeVar("T")


class FrameRing(Generic[T]):
    """SPSC drop-oldest ring of `depth` slots (8 by default, as deployed in the paper)."""

    def __init__(self, depth: int = 8) -> None:
        if isinstance(depth, bool) or not isinstance(depth, int) or not 1 <= depth <= 4096:
            raise InvalidRealtimeOption("ring depth", depth, "an integer in [1, 4096]")
        self.depth = depth
        self._slots: list[tuple[int, T] | None] = [None] * depth
        self._written = 0  # producer only
        self._read = 0  # consumer only
        self._delivered = 0  # consumer only
        self._dropped = 0  # consumer only (drops it has skipped over)
        self._ready = threading.Event()

    # producer --------------------------------------------------------------------------
    def push(self, item: T) -> None:
        """Store an item; overwrites the oldest one when the ring is full. Never blocks."""
        w = self._written
        self._slots[w % self.depth] = (w, item)
        self._written = w + 1
        self._ready.set()

    # consumer --------------------------------------------------------------------------
    def pop(self) -> T | None:
        """The oldest item not yet delivered or dropped, or None when empty."""
        while True:
            w, r = self._written, self._read
            if r >= w:
                return None
            if w - r > self.depth:  # the producer lapped us: those items are gone
                self._dropped += w - self.depth - r
                r = self._read = w - self.depth
            entry = self._slots[r % self.depth]
            if entry is None or entry[0] != r:
                continue  # overwritten between reading _written and the slot: look again
            self._read = r + 1
            self._delivered += 1
            return entry[1]

    def pop_all(self) -> list[T]:
        """Every item available now, oldest first."""
        out: list[T] = []
        while (item := self.pop()) is not None:
            out.append(item)
        return out

    def wait(self, timeout_s: float) -> bool:
        """Sleep until an item may be available or timeout_s [s] passes; True if woken."""
        if self._read < self._written:
            return True
        self._ready.clear()
        if self._read < self._written:  # pushed between the check and the clear
            return True
        return self._ready.wait(timeout_s)

    def wake(self) -> None:
        """Wake a waiting consumer (used to stop it)."""
        self._ready.set()

    # counts (readable from any thread; exact when the producer is idle) -----------------
    @property
    def produced(self) -> int:
        return self._written

    @property
    def delivered(self) -> int:
        return self._delivered

    @property
    def dropped(self) -> int:
        """Items overwritten before the consumer reached them."""
        w, r, d = self._written, self._read, self._dropped
        return d + max(0, w - r - self.depth)

    @property
    def queued(self) -> int:
        """Items waiting now (never more than depth)."""
        return max(0, min(self._written - self._read, self.depth))
