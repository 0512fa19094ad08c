"""No smoothing: the latest valid estimate (missing samples hold the previous one)."""

from __future__ import annotations

import math

__all__ = ["PassThrough"]


class PassThrough:
    """Returns the last valid force estimate [N]."""

    def __init__(self) -> None:
        self._last_t_s = -math.inf
        self._last = math.nan

    def update(self, force_n: float, sigma_n: float, t_s: float) -> float:
        if math.isfinite(t_s) and t_s > self._last_t_s:
            self._last_t_s = t_s
            if math.isfinite(force_n):
                self._last = float(force_n)
        return self._last

    def reset(self) -> None:
        self._last_t_s = -math.inf
        self._last = math.nan
