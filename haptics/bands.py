"""The force bands, defined once for the whole project, and the gating of an estimate.

The bands (the reference study's Green / Yellow / Red, with Red starting at the same edge as
perception's High/Unknown guardrail, so the warning and the band always agree):

- Green  f < GREEN_MAX_N (3.0 N)
- Yellow GREEN_MAX_N <= f < RED_MIN_N (4.5 N)
- Red    f >= RED_MIN_N
- UNKNOWN for a NaN/inf force.

`band_of` (one force) and `band_indices` (an array, 0/1/2) are the only implementations;
perception's guardrails, metrics and plots use them, and HapticConfig's green_max_n /
red_min_n default to these edges. FORCE_RANGE_MAX_N (5.0 N) is the top of the estimator's
trained range: the guardrail's clip and the haptic scaling's full scale.

`classify` gates an estimate with the edges of a HapticConfig (the defaults above unless a
config moves them); UNKNOWN also for a force below force_min_valid_n (out of the trained
range). The numeric value is withheld and the warning (visual flag + vibrotactile pulse train)
takes over when any gate fires, checked in this order:

- INVALID: force, sigma or time stamp NaN/inf, sigma negative, or force out of range;
- RED: force >= red_min_n (the warning fires exactly at the threshold);
- SIGMA: sigma > sigma_gate_n (the validation 95th percentile, passed in);
- UPSTREAM: the estimate carries `withheld=True` (perception's own guardrail fired).

The mapping (haptics.mapping) classifies the larger of the raw and the smoothed force, so a
warning never waits for a smoother (raw), and no number at or above red_min_n is ever shown
while the smoothed value comes back down (smoothed).
"""

from __future__ import annotations

import math
from enum import Enum
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from haptics.errors import InvalidForce

if TYPE_CHECKING:  # haptics.config reads the edges below: no import at run time
    from haptics.config import HapticConfig

__all__ = [
    "BAND_NAMES",
    "FORCE_RANGE_MAX_N",
    "GREEN_MAX_N",
    "RED_MIN_N",
    "Band",
    "Gate",
    "Gating",
    "as_float",
    "band_indices",
    "band_of",
    "classify",
]

GREEN_MAX_N = 3.0
"""Green below, Yellow from here [N]."""
RED_MIN_N = 4.5
"""Red from here on (the High/Unknown guardrail's edge) [N]."""
FORCE_RANGE_MAX_N = 5.0
"""Top of the estimator's trained range (0-5 N): the guardrail's clip, the haptic full scale
[N]."""
BAND_NAMES = ("green", "yellow", "red")
"""The numeric bands in order: band_indices gives their index."""


class Band(Enum):
    GREEN = "green"
    YELLOW = "yellow"
    RED = "red"
    UNKNOWN = "unknown"


def band_of(force_n: float) -> Band:
    """Band of a force [N]: Green < 3.0 <= Yellow < 4.5 <= Red; UNKNOWN when NaN/inf;
    InvalidForce for what is not a number."""
    try:
        f = float(force_n)
    except (TypeError, ValueError) as exc:
        raise InvalidForce(force_n, "not a number") from exc
    if not math.isfinite(f):
        return Band.UNKNOWN
    if f < GREEN_MAX_N:
        return Band.GREEN
    return Band.YELLOW if f < RED_MIN_N else Band.RED


def band_indices(force_n: object) -> np.ndarray:
    """Band index of each force [N] (0 Green, 1 Yellow, 2 Red, as BAND_NAMES), same edges as
    band_of. A NaN/inf force has no numeric band: InvalidForce (a ValueError) naming how many
    there are."""
    try:
        f = np.asarray(force_n, np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidForce(force_n, "not an array of numbers") from exc
    bad = ~np.isfinite(f)
    if bad.any():
        n = int(bad.sum())
        raise InvalidForce(float(f[bad].flat[0]), f"{n} of {f.size} forces are NaN/inf: no band")
    edges = np.array([GREEN_MAX_N, RED_MIN_N])
    return np.searchsorted(edges, f, side="right").astype(np.int64)


class Gate(Enum):
    """Why the numeric value is withheld (NONE: it is shown)."""

    NONE = "none"
    INVALID = "invalid"
    RED = "red"
    SIGMA = "sigma"
    UPSTREAM = "upstream"  # the estimator itself flagged the estimate withheld


class Gating(NamedTuple):
    band: Band
    gate: Gate


def as_float(value: object) -> float:
    """value as a float; NaN for what is not a number (NaN is never shown, always warned)."""
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        return math.nan


def classify(force_n: float, sigma_n: float, config: HapticConfig, t_s: float = 0.0) -> Gating:
    """Band and gate of an estimate force_n [N] with uncertainty sigma_n [N] at time t_s [s],
    with the config's band edges (GREEN_MAX_N / RED_MIN_N unless the config moves them);
    what is not a number is INVALID, as NaN."""
    force_n, sigma_n, t_s = (as_float(v) for v in (force_n, sigma_n, t_s))
    if not math.isfinite(force_n) or force_n < config.force_min_valid_n:
        return Gating(Band.UNKNOWN, Gate.INVALID)
    if force_n >= config.red_min_n:
        band = Band.RED
    elif force_n >= config.green_max_n:
        band = Band.YELLOW
    else:
        band = Band.GREEN
    if not math.isfinite(sigma_n) or sigma_n < 0.0 or not math.isfinite(t_s):
        return Gating(band, Gate.INVALID)
    if band is Band.RED:
        return Gating(band, Gate.RED)
    if sigma_n > config.sigma_gate_n:
        return Gating(band, Gate.SIGMA)
    return Gating(band, Gate.NONE)
