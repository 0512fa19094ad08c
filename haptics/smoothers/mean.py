"""The paper's smoother: the mean of the most recent `window` (5) estimates.

Missing samples (NaN/inf force) are skipped, so the window always holds the last `window`
valid estimates; sigma is not used. Its lag on a step is (window - 1) updates to 100 %, and
(window - 1) / 2 updates on a ramp; its noise std is sigma / sqrt(window).
"""

from __future__ import annotations

import math
from collections import deque

__all__ = ["MeanSmoother"]


class MeanSmoother:
    """Moving average of the last `window` valid force estimates [N]."""

    def __init__(self, window: int = 5) -> None:
        self.window = window
        self._values: deque[float] = deque(maxlen=window)
        self._last_t_s = -math.inf
        self._last = math.nan

    def update(self, force_n: float, sigma_n: float, t_s: float) -> float:
        """Smoothed force [N] after the estimate force_n [N] at t_s [s] (sigma_n unused)."""
        if not (math.isfinite(t_s) and t_s > self._last_t_s):
            return self._last
        self._last_t_s = t_s
        if math.isfinite(force_n):
            self._values.append(float(force_n))
        if self._values:
            n = len(self._values)
            try:
                self._last = math.fsum(self._values) / n
            except OverflowError:  # forces near the float limit: scale first
                self._last = math.fsum(v / n for v in self._values)
            # rounding of sum / n can leave the values' range (12 copies of x -> x + 1 ulp),
            # which would put a constant estimate just below a band edge over it
            self._last = min(max(self._last, min(self._values)), max(self._values))
        return self._last

    def reset(self) -> None:
        self._values.clear()
        self._last_t_s = -math.inf
        self._last = math.nan
