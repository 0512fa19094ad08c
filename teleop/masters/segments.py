"""Scripted master motion: a list of segments, each a pure function of its local time.

Kinds (deflections are SpaceMouse units in [-1, 1], per axis x, y, z, roll, pitch, yaw):
- ``hold``: `axes` held for `duration_s` (all-zero axes: hands off);
- ``ramp``: linear from `start` to `end` over `duration_s`;
- ``sine``: `offset + amplitude * sin(2 pi frequency_hz tau)` (tau from the segment start);
- ``press``: the named `buttons` held for `duration_s` (a click), axes as in `axes` (0 by
  default). Any segment may also hold buttons (`buttons = ["clutch"]`) while it plays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from teleop.errors import ConfigError

__all__ = ["SEGMENT_KINDS", "Segment", "evaluate_segments", "script_duration_s"]

SEGMENT_KINDS = ("hold", "ramp", "sine", "press")
_ZERO = (0.0,) * 6


def _six(name: str, values: tuple[float, ...], limit: float = 1.0) -> None:
    if len(values) != 6 or not all(math.isfinite(v) and abs(v) <= limit for v in values):
        raise ConfigError(name, values, f"six deflections in [-{limit:g}, {limit:g}]")


@dataclass(frozen=True)
class Segment:
    """One piece of a master's script (see the module docstring). duration_s [s]."""

    kind: str
    duration_s: float
    start: tuple[float, ...] = _ZERO
    """hold: the held deflection; ramp: the first; sine: the offset."""
    end: tuple[float, ...] = _ZERO
    """ramp: the last deflection."""
    amplitude: tuple[float, ...] = _ZERO
    """sine: the amplitude per axis."""
    frequency_hz: float = 0.0
    buttons: tuple[str, ...] = ()
    label: str = ""

    def __post_init__(self) -> None:
        if self.kind not in SEGMENT_KINDS:
            raise ConfigError("kind", self.kind, f"one of {list(SEGMENT_KINDS)}")
        if not (math.isfinite(self.duration_s) and 0.0 < self.duration_s <= 3600.0):
            raise ConfigError("duration_s", self.duration_s, "in (0, 3600] s")
        _six("start", self.start)
        _six("end", self.end)
        _six("amplitude", self.amplitude)
        if self.kind == "sine":
            if not (math.isfinite(self.frequency_hz) and 0.0 < self.frequency_hz <= 20.0):
                raise ConfigError("frequency_hz", self.frequency_hz, "in (0, 20] Hz")
            peak = [abs(o) + abs(a) for o, a in zip(self.start, self.amplitude, strict=True)]
            if max(peak) > 1.0 + 1e-12:
                raise ConfigError(
                    "amplitude", self.amplitude, "|offset| + |amplitude| <= 1 on every axis"
                )
        if self.kind == "press" and not self.buttons:
            raise ConfigError("buttons", self.buttons, "at least one button name to press")

    def deflection(self, tau_s: np.ndarray) -> np.ndarray:
        """Deflections (n, 6) at local times tau_s (n,) [s] in [0, duration_s]."""
        tau = np.asarray(tau_s, dtype=float)[:, None]
        s = np.asarray(self.start)
        if self.kind == "ramp":
            return s + (np.asarray(self.end) - s) * (tau / self.duration_s)
        if self.kind == "sine":
            return s + np.asarray(self.amplitude) * np.sin(2 * math.pi * self.frequency_hz * tau)
        return np.broadcast_to(s, (tau.shape[0], 6)).copy()


def script_duration_s(segments: tuple[Segment, ...]) -> float:
    """Total length of a script [s]."""
    return float(sum(s.duration_s for s in segments))


def evaluate_segments(
    segments: tuple[Segment, ...], t_s: np.ndarray, button_names: tuple[str, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Deflections (n, 6), buttons (n, len(button_names)) as 0/1, and the segment index (n,)
    at script times t_s (n,) [s]; after the script's end: rest (index = len(segments))."""
    t = np.asarray(t_s, dtype=float)
    out = np.zeros((t.shape[0], 6))
    buttons = np.zeros((t.shape[0], len(button_names)), dtype=np.int8)
    index = np.full(t.shape[0], len(segments), dtype=np.int64)
    t0 = 0.0
    for k, seg in enumerate(segments):
        t1 = t0 + seg.duration_s
        inside = (t >= t0) & (t < t1)
        if inside.any():
            out[inside] = seg.deflection(t[inside] - t0)
            index[inside] = k
            for name in seg.buttons:
                buttons[inside, button_names.index(name)] = 1
        t0 = t1
    return out, buttons, index
