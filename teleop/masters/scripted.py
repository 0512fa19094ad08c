"""The scripted SpaceMouse: pyspacemouse's state, played from segments at a device rate.

Samples fall at k / rate_hz (60-125 Hz, a SpaceMouse's report rate); `read(t)` returns the
latest sample at or before t (zero-order hold). Optional hand tremor (two sines per axis at
`tremor_frequency_hz` and 1.31x it, seeded random phases, rotation axes at half the
amplitude) and white noise (`noise_std` per sample) are added, then every axis is clipped to
[-1, 1]. After the script ends the hand lets go: every axis 0, no button. The same seed and
name give the same samples (the random stream is seeded by (seed, crc32(name))).
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

import numpy as np

from teleop.errors import ConfigError
from teleop.masters.base import Master, MasterState
from teleop.masters.segments import Segment, evaluate_segments, script_duration_s

__all__ = ["DEFAULT_BUTTONS", "HandNoise", "ScriptedSpaceMouse"]

DEFAULT_BUTTONS = ("clutch", "gripper", "mode", "aux")
"""Button names in index order (a 4-button SpaceMouse; the mapping gives them their roles)."""


@dataclass(frozen=True)
class HandNoise:
    """Tremor amplitude [-] and frequency [Hz], white-noise std [-] per sample."""

    tremor_amplitude: float = 0.0
    tremor_frequency_hz: float = 9.0
    noise_std: float = 0.0

    def __post_init__(self) -> None:
        for name, hi in (("tremor_amplitude", 0.5), ("noise_std", 0.5)):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v <= hi):
                raise ConfigError(name, v, f"in [0, {hi}]")
        f = self.tremor_frequency_hz
        if not (math.isfinite(f) and 0.5 <= f <= 30.0):
            raise ConfigError("tremor_frequency_hz", f, "in [0.5, 30] Hz")


class ScriptedSpaceMouse(Master):
    """A SpaceMouse whose hand follows a script (see the module docstring)."""

    def __init__(
        self,
        name: str,
        segments: tuple[Segment, ...],
        *,
        rate_hz: float = 100.0,
        button_names: tuple[str, ...] = DEFAULT_BUTTONS,
        noise: HandNoise | None = None,
        seed: int = 0,
    ) -> None:
        super().__init__(name)
        if not (math.isfinite(rate_hz) and 60.0 <= rate_hz <= 125.0):
            raise ConfigError("rate_hz", rate_hz, "in [60, 125] Hz (a SpaceMouse's rate)")
        for seg in segments:
            unknown = [b for b in seg.buttons if b not in button_names]
            if unknown:
                raise ConfigError("buttons", unknown[0], f"one of {list(button_names)}")
        self.segments = tuple(segments)
        self.rate_hz = float(rate_hz)
        self.button_names = tuple(button_names)
        self.noise = noise or HandNoise()
        self.seed = int(seed)
        self.duration_s = script_duration_s(self.segments)
        self._axes = np.zeros((0, 6))
        self._buttons = np.zeros((0, len(button_names)), dtype=np.int8)
        self._index = np.zeros(0, dtype=np.int64)

    def _open(self) -> None:
        n = math.floor(self.duration_s * self.rate_hz + 1e-9) + 1
        t = np.arange(n) / self.rate_hz
        axes, buttons, index = evaluate_segments(self.segments, t, self.button_names)
        rng = np.random.default_rng([self.seed, zlib.crc32(self.name.encode())])
        nz = self.noise
        if nz.tremor_amplitude > 0:
            phase = rng.uniform(0.0, 2 * math.pi, size=(2, 6))
            w = 2 * math.pi * nz.tremor_frequency_hz
            scale = np.array([1, 1, 1, 0.5, 0.5, 0.5]) * nz.tremor_amplitude / 2
            tremor = np.sin(w * t[:, None] + phase[0]) + np.sin(1.31 * w * t[:, None] + phase[1])
            axes = axes + tremor * scale
        if nz.noise_std > 0:
            axes = axes + rng.normal(0.0, nz.noise_std, size=axes.shape)
        active = index < len(self.segments)
        axes[~active] = 0.0
        self._axes = np.clip(axes, -1.0, 1.0)
        self._buttons = buttons
        self._index = index

    def _close(self) -> None:
        pass

    def sample_index(self, t_s: float) -> int:
        """The device sample in effect at time t_s [s] (-1 before the first)."""
        return math.floor(t_s * self.rate_hz + 1e-9) if t_s >= 0 else -1

    def segment_at(self, t_s: float) -> int:
        """Index of the script segment playing at t_s (len(segments) once it has ended)."""
        k = self.sample_index(t_s)
        if k < 0:
            return 0
        return int(self._index[k]) if k < len(self._index) else len(self.segments)

    def _read(self, t_s: float) -> MasterState:
        k = self.sample_index(t_s)
        if k < 0 or k >= len(self._axes):
            return MasterState.rest(max(k, 0) / self.rate_hz, len(self.button_names))
        a = self._axes[k]
        return MasterState(
            k / self.rate_hz,
            float(a[0]),
            float(a[1]),
            float(a[2]),
            float(a[3]),
            float(a[4]),
            float(a[5]),
            tuple(int(b) for b in self._buttons[k]),
        )
