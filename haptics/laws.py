"""The mapping laws, one pure scalar function per stage, applied in this order:

1. Linear scaling (paper Eq. 3): the predicted range maps onto the device range,
       F_dev = clip(F_hat, clip_min_n, F_max_pred) * F_max_dev / F_max_pred        [N]
   and the command is that force normalised by the device's full range F_full (the
   Omega 7's 12 N, which the device multiplies the command by when it renders it),
       x = F_dev / F_full = clip(F_hat, clip_min_n, F_max_pred) / F_max_pred * F_max_dev / F_full
   so with F_max_dev = F_full = 12 N the 0-5 N range spans x in [0, 1].
2. Gain, scheduled by the uncertainty (falls monotonically as sigma rises):
       k_eff(sigma) = k / (1 + (sigma / sigma_half)^2),   y = k_eff * x
   k_eff(0) = k, k_eff(sigma_half) = k / 2, -> 0 as sigma -> inf; a NaN, inf or negative
   sigma gives k_eff = 0 (no magnitude without a valid uncertainty; bands.py gates it).
3. Dead band (threshold): d = sign(y) * max(|y| - delta, 0): cues weaker than delta are not
   rendered, and the law stays continuous and monotone (no jump at the threshold).
4. First-order smoothing (jitter): s_k = s_{k-1} + a (d_k - s_{k-1}),
       a = 1 - exp(-dt / tau)   (tau = 0: a = 1, no smoothing),
   dt being the time between accepted estimates; exact for a piecewise-constant input.
5. Saturation (comfort): u = clip(s, -u_max, u_max).

Every stage is monotone non-decreasing in its input, so the whole map is monotone in force.
"""

from __future__ import annotations

import math

__all__ = [
    "dead_band",
    "effective_gain",
    "first_order",
    "saturate",
    "scale_to_unit",
    "steps_to_90_percent",
]


def scale_to_unit(
    force_n: float, force_max_pred_n: float, clip_min_n: float = 0.0, full_scale: float = 1.0
) -> float:
    """Normalised command x [-] of an estimate force_n [N] (step 1); NaN stays NaN.

    full_scale: F_max_dev / F_full [-], the part of the device range the predicted range uses.
    """
    if math.isnan(force_n):
        return math.nan
    return min(max(force_n, clip_min_n), force_max_pred_n) / force_max_pred_n * full_scale


def effective_gain(sigma_n: float, gain: float, sigma_half_n: float) -> float:
    """k_eff [-] for an uncertainty sigma_n [N] (step 2): gain / (1 + (sigma/sigma_half)^2)."""
    if not math.isfinite(sigma_n) or sigma_n < 0.0:
        return 0.0
    if math.isinf(sigma_half_n):
        return gain
    ratio = sigma_n / sigma_half_n
    if ratio > 1e150:  # ratio**2 would overflow; the gain is 0 to double precision anyway
        return 0.0
    return gain / (1.0 + ratio * ratio)


def dead_band(y: float, deadband: float) -> float:
    """Shrink y [-] towards zero by deadband [-] (step 3)."""
    return math.copysign(max(abs(y) - deadband, 0.0), y) if abs(y) > deadband else 0.0


def first_order(previous: float, target: float, dt_s: float, tau_s: float) -> float:
    """One step of the first-order low-pass [-] over dt_s [s] with time constant tau_s [s]."""
    if tau_s <= 0.0 or math.isinf(dt_s):
        return target
    a = -math.expm1(-max(dt_s, 0.0) / tau_s)
    return previous + a * (target - previous)


def saturate(y: float, u_max: float) -> float:
    """Clip y [-] to [-u_max, u_max] (step 5); NaN gives 0 (never an unbounded cue)."""
    if math.isnan(y):
        return 0.0
    return min(max(y, -u_max), u_max)


def steps_to_90_percent(dt_s: float, tau_s: float) -> int:
    """Updates the first-order stage needs to cover 90 % of a step, at spacing dt_s [s]."""
    if tau_s <= 0.0:
        return 1
    # the first post-step update already covers a fraction a of the step
    return max(1, math.ceil(math.log(0.1) / (-dt_s / tau_s)))
