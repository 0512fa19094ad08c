"""What the real-time workers need from the loop: the interfaces they drive.

- SimStage (physics thread): paced stepping with the control stages inside (master read,
  mapping, IK at the control rate), the frames as they fall due, and the snapshot of a state.
- EstimatorStage (inference thread): a frame -> a prepared input (timed as `preprocess`)
  -> one force estimate per instrument (timed as `network`).
- The haptic mapping is haptics.HapticMapper (one per instrument) and the devices are
  haptics.HapticDevice instances; they need no adapter.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol

from haptics.command import ForceEstimateLike
from teleop.realtime.frame import CapturedFrame

__all__ = ["EstimatorStage", "SimStage"]


class SimStage(Protocol):
    """The simulation with its control stages, stepped by the physics worker."""

    @property
    def dt_s(self) -> float:
        """Physics step [s] (5 ms)."""
        ...

    @property
    def time_s(self) -> float:
        """Simulated time of the current state [s]."""
        ...

    def steps_until_event(self) -> int:
        """Steps (>= 1) until the next control tick (the longest batch worth taking)."""
        ...

    def advance(self, n: int, on_frame: Callable[[int], None]) -> None:
        """Step n times, running the control stages at their ticks and calling on_frame(k)
        at every state that is frame k (60 FPS of sim time); raises on sim trouble."""
        ...

    def fill(self, buffer: Any) -> Mapping[str, Any]:
        """Snapshot the current state into a renderer buffer; return its ground truth."""
        ...


class EstimatorStage(Protocol):
    """Frame -> estimates, in two timed parts."""

    @property
    def sides(self) -> tuple[str, ...]:
        """The instruments it estimates ("left", "right")."""
        ...

    def preprocess(self, frame: CapturedFrame) -> Any:
        """Check and prepare the frame (raises the perception error of a bad frame)."""
        ...

    def infer(self, prepared: Any, frame: CapturedFrame) -> Mapping[str, ForceEstimateLike]:
        """One guarded estimate per side (force_n [N], sigma_n [N], t_exposure_s [s]: the
        frame's wall-clock t_exposure_s, which the haptic mapping and the watchdog use)."""
        ...
