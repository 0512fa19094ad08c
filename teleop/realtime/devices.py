"""A virtual Omega 7 whose render log is bounded, for runs of any length.

haptics.VirtualOmega7 records every servo tick in a list (1 kHz: ~0.1 MB per second, 60 MB
in a 10-minute soak). The real-time mode renders on this subclass instead: the same device,
its log kept to the last `log_ticks` ticks (`log()` returns those).
"""

from __future__ import annotations

from collections import deque

from haptics.config import Omega7Config
from haptics.omega7 import VirtualOmega7

__all__ = ["BoundedOmega7"]


class BoundedOmega7(VirtualOmega7):
    """VirtualOmega7 keeping the last `log_ticks` servo ticks of its log."""

    def __init__(
        self, config: Omega7Config | None = None, *, n_buttons: int = 1, log_ticks: int = 10_000
    ) -> None:
        self.log_ticks = int(log_ticks)
        super().__init__(config, n_buttons=n_buttons)

    def _reset_outputs(self) -> None:
        super()._reset_outputs()
        self._log = deque(maxlen=self.log_ticks)  # type: ignore[assignment]
