"""Options of the real-time mode (units in the names; checked on construction)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from teleop.realtime.dilation import DilationPolicy
from teleop.realtime.errors import InvalidRealtimeOption

__all__ = ["RealtimeConfig"]


def _number(name: str, v: object, lo: float, hi: float, *, inf: bool = False) -> None:
    ok = isinstance(v, int | float) and not isinstance(v, bool)
    if ok and not (inf and v == math.inf):
        ok = lo <= v <= hi  # type: ignore[operator]
    if not ok:
        extra = " (inf allowed)" if inf else ""
        raise InvalidRealtimeOption(name, v, f"a number in [{lo}, {hi}]{extra}")


def _integer(name: str, v: object, lo: int, hi: int) -> None:
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise InvalidRealtimeOption(name, v, f"an integer in [{lo}, {hi}]")


@dataclass(frozen=True)
class RealtimeConfig:
    """infer_every: inference on every Nth frame [-] (10: ~6 Hz at 60 FPS).
    ring_depth: frames between capture and inference [-] (8). capture_buffers: scene
    snapshots capture may hold [-]. max_batch_steps: physics steps per batch at most [-].
    haptic_rate_max_hz: cap of the haptic I/O rate [Hz] (the device's servo rate, at most
    this). stale_after_s: the watchdog's limit on the exposure age of a rendered magnitude [s]
    (x the dilation). max_consecutive_errors: inference errors in a row that end the run.
    black_level: a frame with every pixel <= this (of 255) is black [-].
    device_retry_s, device_timeout_s: reconnect interval and how long a lost haptic device
    may stay lost [s]. stop_timeout_s: time the threads get to stop [s] (a thread stuck in
    native code, e.g. a hung estimator, is left behind after it: Ctrl-C ends within 1 s).
    startup_timeout_s: time capture and the estimator get to open [s].
    gil_switch_interval_s: the interpreter's thread switch interval during the run [s]
    (Python's default is 5 ms: a thread waiting for the GIL, e.g. inference between two
    native calls, waits up to that long while physics runs Python; 0.5 ms cut the median
    camera-to-haptic latency by ~2.5 ms here, docs/realtime.md). Restored after the run.
    """

    infer_every: int = 10
    ring_depth: int = 8
    capture_buffers: int = 3
    max_batch_steps: int = 4
    haptic_rate_max_hz: float = 250.0
    stale_after_s: float = 0.5
    max_consecutive_errors: int = 3
    black_level: int = 8
    device_retry_s: float = 0.2
    device_timeout_s: float = 5.0
    stop_timeout_s: float = 0.8
    startup_timeout_s: float = 60.0
    gil_switch_interval_s: float = 0.0005
    dilation: DilationPolicy = field(default_factory=DilationPolicy)

    def __post_init__(self) -> None:
        _integer("infer_every", self.infer_every, 1, 1000)
        _integer("ring_depth", self.ring_depth, 1, 4096)
        _integer("capture_buffers", self.capture_buffers, 1, 64)
        _integer("max_batch_steps", self.max_batch_steps, 1, 1000)
        _number("haptic_rate_max_hz", self.haptic_rate_max_hz, 1.0, 20_000.0)
        _number("stale_after_s", self.stale_after_s, 0.001, 60.0)
        _integer("max_consecutive_errors", self.max_consecutive_errors, 1, 1_000_000)
        _integer("black_level", self.black_level, 0, 254)
        _number("device_retry_s", self.device_retry_s, 0.001, 60.0)
        _number("device_timeout_s", self.device_timeout_s, 0.0, 3600.0)
        _number("stop_timeout_s", self.stop_timeout_s, 0.05, 60.0)
        _number("startup_timeout_s", self.startup_timeout_s, 0.1, 3600.0)
        _number("gil_switch_interval_s", self.gil_switch_interval_s, 1e-5, 0.1)
        if not isinstance(self.dilation, DilationPolicy):
            raise InvalidRealtimeOption("dilation", self.dilation, "a DilationPolicy")

    def haptic_rate_hz(self, servo_rate_hz: float) -> float:
        """The I/O rate for a device servo rate [Hz]: the servo rate, capped."""
        return min(float(servo_rate_hz), self.haptic_rate_max_hz)
