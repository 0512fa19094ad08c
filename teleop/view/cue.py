"""What an instrument's cue shows: the arrow's colour and length, the truth tick, the haptic
bar and the warning, from one `InstrumentTick` (a pure function, no meshcat).

Colour by band: Green / Yellow / Red. At Red the number is withheld (the High gate) but the
band is known, so the arrow is red; any other withheld estimate (sigma above its gate, an
invalid or upstream-flagged estimate: "Unknown") and the `unknown` band are grey.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from teleop.tick import InstrumentTick
from teleop.view.config import ViewConfig
from teleop.view.errors import InvalidViewOption

__all__ = ["BANDS", "CUE_COLOURS", "CUE_RGB", "Cue", "cue_of"]

BANDS: tuple[str, ...] = ("green", "yellow", "red", "unknown")
CUE_COLOURS: tuple[str, ...] = ("green", "yellow", "red", "grey")
CUE_RGB: dict[str, tuple[float, float, float]] = {
    "green": (0.10, 0.72, 0.20),
    "yellow": (0.98, 0.80, 0.05),
    "red": (0.92, 0.03, 0.03),
    "grey": (0.55, 0.55, 0.58),
}
_UNKNOWN_LENGTH_N = 1.0  # a grey stub when there is no number at all


class Cue(NamedTuple):
    """One instrument's cue [m]; lengths are along the cue's axis from its base."""

    colour: str  # one of CUE_COLOURS
    arrow_length_m: float
    truth_length_m: float
    haptic_length_m: float
    warning: bool


def _length_m(force_n: float, cfg: ViewConfig) -> float:
    return min(max(force_n, 0.0), cfg.force_full_scale_n) * cfg.arrow_m_per_n


def cue_of(inst: InstrumentTick, cfg: ViewConfig) -> Cue:
    """The cue of one instrument at one tick; raises InvalidViewOption for a band outside
    BANDS (the loop's contract)."""
    if inst.band not in BANDS:
        raise InvalidViewOption("band", inst.band, f"one of {list(BANDS)}")
    if inst.band == "red":
        colour = "red"
    elif inst.withheld or inst.band == "unknown":
        colour = "grey"
    else:
        colour = inst.band
    est = inst.force_est_n
    arrow = _length_m(est if math.isfinite(est) else _UNKNOWN_LENGTH_N, cfg)
    truth = _length_m(inst.force_true_n if math.isfinite(inst.force_true_n) else 0.0, cfg)
    cmd = abs(inst.haptic_cmd_n) if math.isfinite(inst.haptic_cmd_n) else 0.0
    return Cue(colour, arrow, truth, _length_m(cmd, cfg), bool(inst.warning))
