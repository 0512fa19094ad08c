"""The lockstep loop's estimator on its own thread: submitted at its frame, taken when due.

An estimate takes effect `latency_s` after its frame's exposure (teleop.loop), so the loop
need not wait for it at the frame: one worker thread runs the estimator while the loop steps
the physics on (onnxruntime, torch and mj_step release the GIL, so on two cores they
overlap), and the loop takes each result at its effect time, waiting only if it is not
ready yet. One worker, first in first out: the estimator gets the same calls in the same
order as it would inline, so a run's trace stays the same bit for bit; an estimator's
exception reaches the loop when its result is taken.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Iterator, Mapping
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np

from teleop.estimators.base import Estimate, Estimator, FrameContext

__all__ = ["EstimatePipeline"]


class EstimatePipeline:
    """Estimates in flight, in submission order; `cpu_s` is the estimator thread's CPU time
    [s] over the results taken so far."""

    def __init__(self, estimator: Estimator) -> None:
        self.estimator = estimator
        self.cpu_s = 0.0
        self._pool: ThreadPoolExecutor | None = None  # started at the first frame
        self._queue: deque[tuple[float, FrameContext, Future]] = deque()

    def _call(
        self, image: np.ndarray | None, ctx: FrameContext
    ) -> tuple[Mapping[str, Estimate], float]:
        cpu0 = time.thread_time()
        out = self.estimator.estimate(image, ctx)
        return out, time.thread_time() - cpu0

    def submit(self, effect_s: float, image: np.ndarray | None, ctx: FrameContext) -> None:
        """Start estimating a frame whose result takes effect at effect_s [s] (simulated)."""
        if self._pool is None:
            self._pool = ThreadPoolExecutor(1, thread_name_prefix="silsim-estimator")
        self._queue.append((effect_s, ctx, self._pool.submit(self._call, image, ctx)))

    def due(self, t_s: float) -> Iterator[tuple[float, FrameContext, Mapping[str, Estimate]]]:
        """(effect time [s], context, estimates) of every submitted frame whose effect time
        is <= t_s [s], oldest first; waits for a result that is not ready."""
        while self._queue and self._queue[0][0] <= t_s + 1e-12:
            effect_s, ctx, future = self._queue.popleft()
            out, cpu_s = future.result()
            self.cpu_s += cpu_s
            yield effect_s, ctx, out

    def close(self) -> None:
        """Stop the worker (a call in progress finishes; queued ones are dropped)."""
        self._queue.clear()
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
