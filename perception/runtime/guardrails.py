"""Guardrails on a raw estimate (the paper's section 2.2): clip, bands, High/Unknown gate.

(i) Numbers are clipped to [0, 5] N, the trained range. (ii) At >= 4.5 N (the edge of the Red
band), or when sigma exceeds the checkpoint's gate, the value is withheld: band
`high_unknown`, `withheld=True` (the interface shows "High/Unknown" and the haptic side
warns); `force_n` still holds the clipped number for logging, and consumers must not display
or render it as a force while `withheld` is set. (iii) A non-finite output or sigma is
Unknown, as a hidden tip is: force and sigma NaN, withheld, never a number (the haptic gate
reads NaN as Unknown and warns). The sigma and its gate are the checkpoint's calibrated ones
where it has them (the shipped model: a conformal fit on the embedding's Mahalanobis distance
and the estimate, its gate set to catch errors > 0.5 N; perception.runtime.calibrated), else
the head's MC-dropout sigma against its validation 95th percentile, the paper's gate.

The band edges and the trained range are the project's one definition, haptics.bands (Green
f < 3.0 N, Yellow 3.0 <= f < 4.5 N, Red f >= 4.5 N); GREEN_MAX_N and RED_MIN_N are re-exported
here for old imports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import NamedTuple

from haptics.bands import FORCE_RANGE_MAX_N, GREEN_MAX_N, RED_MIN_N
from haptics.bands import Band as _HapticBand
from haptics.bands import band_of as _band_of
from perception.errors import InvalidConfig

__all__ = [
    "GREEN_MAX_N",
    "RED_MIN_N",
    "Band",
    "ForceEstimate",
    "GuardrailConfig",
    "apply_guardrails",
    "band_of",
    "unknown_estimate",
]


class Band(StrEnum):
    """Force band of an estimate; HIGH_UNKNOWN when the value is withheld."""

    GREEN = "green"
    YELLOW = "yellow"
    RED = "red"
    HIGH_UNKNOWN = "high_unknown"


def band_of(force_n: float) -> Band:
    """Numeric band of a force [N] (haptics.bands.band_of): Green < 3.0 <= Yellow < 4.5 <= Red;
    HIGH_UNKNOWN for a NaN/inf force."""
    band = _band_of(force_n)
    return Band.HIGH_UNKNOWN if band is _HapticBand.UNKNOWN else Band(band.value)


class ForceEstimate(NamedTuple):
    """One guarded estimate: force [N] (clipped), sigma [N], mid-exposure time [s], band,
    whether the number is withheld (High/Unknown), and the unclipped network output [N]."""

    force_n: float
    sigma_n: float
    t_exposure_s: float
    band: Band
    withheld: bool
    raw_force_n: float


@dataclass(frozen=True)
class GuardrailConfig:
    """Clip range [N], High/Unknown threshold [N] and the sigma gate [N]."""

    min_force_n: float = 0.0
    max_force_n: float = FORCE_RANGE_MAX_N
    high_force_n: float = RED_MIN_N
    sigma_gate_n: float = math.inf

    def __post_init__(self) -> None:
        if not self.min_force_n < self.high_force_n <= self.max_force_n:
            raise InvalidConfig(
                "high_force_n", self.high_force_n, f"in ({self.min_force_n}, {self.max_force_n}]"
            )
        if not self.sigma_gate_n > 0:
            raise InvalidConfig("sigma_gate_n", self.sigma_gate_n, "> 0 (inf: no gate)")


def unknown_estimate(t_exposure_s: float, raw_force_n: float = math.nan) -> ForceEstimate:
    """An estimate with no number (NaN), withheld, High/Unknown: a tip that cannot be seen, or
    a network output that is not finite (`raw_force_n` keeps it for logging)."""
    return ForceEstimate(
        math.nan, math.nan, float(t_exposure_s), Band.HIGH_UNKNOWN, True, raw_force_n
    )


def apply_guardrails(
    raw_force_n: float, sigma_n: float, t_exposure_s: float, config: GuardrailConfig
) -> ForceEstimate:
    """Clip, gate and band one raw estimate. A non-finite output is Unknown: NaN, withheld."""
    raw, sigma = float(raw_force_n), float(sigma_n)
    if not (math.isfinite(raw) and math.isfinite(sigma)):
        return unknown_estimate(t_exposure_s, raw)
    force = min(max(raw, config.min_force_n), config.max_force_n)
    withheld = bool(force >= config.high_force_n or sigma > config.sigma_gate_n)
    band = Band.HIGH_UNKNOWN if withheld else band_of(force)
    return ForceEstimate(force, sigma, float(t_exposure_s), band, withheld, raw)
