"""The latest value of a stream, published by one thread and read by others (zero-order hold).

The haptic I/O worker consumes the latest command this way: it never waits for a new one and
keeps rendering the last one it read until the next arrives (or the watchdog retires it).
`publish` is one reference store of a `(sequence, value)` tuple, so a reader always sees a
consistent pair.
"""

from __future__ import annotations

from typing import Generic, NamedTuple, TypeVar

__all__ = ["Latest", "Mailbox"]

T = TypeVar("T")


class Latest(NamedTuple, Generic[T]):
    """A published value and its sequence number (0: nothing published yet)."""

    seq: int
    value: T | None


class Mailbox(Generic[T]):
    """Single-writer latest-value slot."""

    def __init__(self) -> None:
        self._latest: Latest[T] = Latest(0, None)

    def publish(self, value: T) -> int:
        """Replace the held value; returns its sequence number (1, 2, ...)."""
        seq = self._latest.seq + 1
        self._latest = Latest(seq, value)
        return seq

    def read(self) -> Latest[T]:
        """The latest (sequence, value); (0, None) before the first publish."""
        return self._latest
