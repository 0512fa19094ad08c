"""Per-frame timing records kept in compact arrays (a soak run must not grow by records).

One record per inferred frame: exposure, ready, popped, preprocessed, network done, issued
(wall times [s]), from which the stage durations follow: render = ready - exposure (the
snapshot handed to the render thread, drawn and read back), queueing = popped - ready (in the
ring, until the inference thread takes it), preprocess, network (backbone + head +
guardrails), mapping (haptic mapping until the command is published). The stages tile the
latency exactly: latency = issued - exposure = their sum.
"""

from __future__ import annotations

import math
from array import array
from typing import NamedTuple

import numpy as np

__all__ = ["STAGES", "LatencyLog", "Percentiles", "percentiles"]

STAGES = ("render", "queueing", "preprocess", "network", "mapping")
_FIELDS = ("exposure", "ready", "popped", "preprocessed", "networked", "issued")


class Percentiles(NamedTuple):
    """Median, 95th and 99th percentile [ms] of n samples (nan when there are none)."""

    median_ms: float
    p95_ms: float
    p99_ms: float
    n: int


def percentiles(samples_s: np.ndarray | list[float]) -> Percentiles:
    a = np.asarray(samples_s, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return Percentiles(math.nan, math.nan, math.nan, 0)
    q = np.percentile(a, [50, 95, 99]) * 1e3
    return Percentiles(float(q[0]), float(q[1]), float(q[2]), int(a.size))


class LatencyLog:
    """Appended by the inference thread only; read after the run (or between windows)."""

    def __init__(self) -> None:
        self._cols = {f: array("d") for f in _FIELDS}
        self._index = array("q")

    def __len__(self) -> int:
        return len(self._index)

    def add(
        self,
        index: int,
        exposure: float,
        ready: float,
        popped: float,
        preprocessed: float,
        networked: float,
        issued: float,
    ) -> None:
        """One inferred frame's wall times [s] (append the index last: readers use its length)."""
        for f, v in zip(
            _FIELDS, (exposure, ready, popped, preprocessed, networked, issued), strict=True
        ):
            self._cols[f].append(v)
        self._index.append(index)

    def column(self, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        n = len(self._index) if stop is None else stop
        # slice first (one C call under the GIL): a numpy view of the live array would block
        # the writer's append (BufferError on resize)
        part = self._cols[name][start:n]
        return np.frombuffer(part, dtype=float).copy() if len(part) else np.zeros(0)

    def latency_s(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        return self.column("issued", start, stop) - self.column("exposure", start, stop)

    def stages_s(self, start: int = 0, stop: int | None = None) -> dict[str, np.ndarray]:
        c = {f: self.column(f, start, stop) for f in _FIELDS}
        return {
            "render": c["ready"] - c["exposure"],
            "queueing": c["popped"] - c["ready"],
            "preprocess": c["preprocessed"] - c["popped"],
            "network": c["networked"] - c["preprocessed"],
            "mapping": c["issued"] - c["networked"],
        }
