"""The vibrotactile warning: a rectangular pulse train, a pure function of time.

Law: with period T = 1 / frequency_hz and phase p = ((t - t_start) mod T) / T,

    a(t) = amplitude   if 0 <= p < duty
    a(t) = 0           otherwise,        and a(t) = 0 for t < t_start or non-finite t.

`amplitude` is unitless (a fraction of the device's translational force range), so the
device renders amplitude * force_max_n [N] during each pulse. The defaults (4 Hz, 50 % duty,
0.25) give four distinct 125 ms taps per second: slow enough to be felt as discrete pulses
(not as a buzz), and far below the 1 kHz servo's Nyquist rate; the paper preset lowers it to
1 Hz because its 4 Hz servo cannot render anything faster than 2 Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from haptics.validation import number

__all__ = ["PulseTrain"]


@dataclass(frozen=True)
class PulseTrain:
    """A rectangular vibrotactile pulse train.

    frequency_hz: pulse repetition rate [Hz], in (0, 500].
    duty: fraction of each period the pulse is on [-], in (0, 1].
    amplitude: pulse height [-, fraction of the device force range], in (0, 1].
    """

    frequency_hz: float = 4.0
    duty: float = 0.5
    amplitude: float = 0.25

    def __post_init__(self) -> None:
        number("warning.frequency_hz", self.frequency_hz, 0.0, 500.0, lo_open=True)
        number("warning.duty", self.duty, 0.0, 1.0, lo_open=True)
        number("warning.amplitude", self.amplitude, 0.0, 1.0, lo_open=True)

    def amplitude_at(self, t_s: float, t_start_s: float = 0.0) -> float:
        """Vibration amplitude [-] at time t_s [s] of a train that started at t_start_s [s]."""
        elapsed_s = t_s - t_start_s
        if not math.isfinite(elapsed_s) or elapsed_s < 0.0:
            return 0.0
        phase = (elapsed_s * self.frequency_hz) % 1.0
        return self.amplitude if phase < self.duty else 0.0

    def min_render_rate_hz(self) -> float:
        """Lowest servo rate [Hz] that can show one on and one off sample per period."""
        on_off = min(self.duty, 1.0 - self.duty) if self.duty < 1.0 else 1.0
        return self.frequency_hz / on_off
