"""Band classification and gating of an estimate.

Bands (configurable in HapticConfig): Green F < green_max_n (3 N), Yellow green_max_n <= F <
red_min_n (4.5 N), Red F >= red_min_n; UNKNOWN for a NaN/inf force or one below
force_min_valid_n (out of the trained range). The numeric value is withheld and the warning
(visual flag + vibrotactile pulse train) takes over when any gate fires, checked in this order:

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
from typing import NamedTuple

from haptics.config import HapticConfig

__all__ = ["Band", "Gate", "Gating", "classify"]


class Band(Enum):
    GREEN = "green"
    YELLOW = "yellow"
    RED = "red"
    UNKNOWN = "unknown"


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


def classify(force_n: float, sigma_n: float, config: HapticConfig, t_s: float = 0.0) -> Gating:
    """Band and gate of an estimate force_n [N] with uncertainty sigma_n [N] at time t_s [s]."""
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
