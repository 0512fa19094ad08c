"""The force -> haptic-command map as one pure function (the filter state passed in and out).

`map_force(estimate, config, state)` runs the laws of haptics.laws in their order (scaling,
sigma-scheduled gain, dead band, first-order smoothing, saturation) and the gating of
haptics.bands, and returns the command and the next filter state. It never raises for any
numeric input and always returns a finite amplitude in [-u_max, u_max].

Time stamps: an estimate whose t_exposure_s is not later than the state's (duplicate or out of
order) is stale: the filter is not updated and the held amplitude is re-issued, unless the
stale estimate itself trips a gate, in which case it still yields the warning (conservative).
A NaN/inf time stamp trips the INVALID gate and leaves the state untouched. Samples with no
usable magnitude (NaN force or invalid sigma) hold the filter output but advance its clock.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from haptics.bands import Gate, as_float, classify
from haptics.command import ForceEstimateLike, HapticCommand, Mode
from haptics.config import HapticConfig
from haptics.errors import ConfigError
from haptics.laws import dead_band, effective_gain, first_order, saturate, scale_to_unit

__all__ = ["FilterState", "MappingStep", "map_force"]


class FilterState(NamedTuple):
    """First-order filter output y [-] (before saturation) and its time stamp t_s [s]."""

    y: float
    t_s: float


class MappingStep(NamedTuple):
    command: HapticCommand
    state: FilterState | None


def check_estimate(estimate: object) -> None:
    """ConfigError unless `estimate` has the fields of an estimate (its values may be NaN:
    they are warned, never shown)."""
    if not all(hasattr(estimate, a) for a in ("force_n", "sigma_n", "t_exposure_s")):
        raise ConfigError("estimate", estimate, "an estimate with force_n, sigma_n, t_exposure_s")


def map_force(
    estimate: ForceEstimateLike,
    config: HapticConfig,
    state: FilterState | None = None,
    *,
    smoothed_force_n: float | None = None,
    t_issued_s: float | None = None,
) -> MappingStep:
    """Map one estimate to a command.

    estimate: force_n [N], sigma_n [N], t_exposure_s [s]; gating judges the raw values, and
        the band the larger of the raw and the smoothed force. An optional attribute
        `withheld` set to True (the estimator's own guardrail) also gives the warning.
    state: the previous FilterState (None before the first estimate).
    smoothed_force_n: the smoother's output [N] to use for the magnitude (default: the raw
        force). t_issued_s: issue time [s] (default: the exposure time, or the last one).
    """
    check_estimate(estimate)
    force_n = as_float(estimate.force_n)
    sigma_n = as_float(estimate.sigma_n)
    t_s = as_float(estimate.t_exposure_s)
    magnitude_n = force_n
    if smoothed_force_n is not None and math.isfinite(as_float(smoothed_force_n)):
        magnitude_n = as_float(smoothed_force_n)
    gating = classify(force_n, sigma_n, config, t_s)
    if gating.gate is not Gate.INVALID and magnitude_n > force_n:
        # judge the larger of raw and smoothed: the warning starts with the raw estimate and
        # lasts while the smoothed value (the number that would be shown) is still in Red
        gating = classify(magnitude_n, sigma_n, config, t_s)
    # any true value withholds (numpy's bool too: `is True` let a withheld number through)
    if gating.gate is Gate.NONE and bool(getattr(estimate, "withheld", False)):
        gating = gating._replace(gate=Gate.UPSTREAM)
    target = math.nan
    if math.isfinite(magnitude_n) and math.isfinite(sigma_n) and sigma_n >= 0.0:
        x = scale_to_unit(
            magnitude_n,
            config.force_max_pred_n,
            config.clip_min_n,
            config.device_force_max_n / config.device.force_max_n,
        )
        k = effective_gain(sigma_n, config.gain, config.sigma_half_n)
        target = dead_band(k * x, config.deadband)

    held = state.y if state is not None else 0.0
    stale = not math.isfinite(t_s) or (state is not None and not t_s > state.t_s)
    if stale:
        new_state, y = state, held
    elif math.isnan(target):
        new_state = FilterState(held, t_s)
        y = held
    elif state is None:
        y = target  # the filter starts at the first value: no start-up transient
        new_state = FilterState(y, t_s)
    else:
        y = first_order(state.y, target, t_s - state.t_s, config.tau_s)
        new_state = FilterState(y, t_s)
    amplitude = saturate(y, config.u_max)

    if t_issued_s is None or not math.isfinite(as_float(t_issued_s)):
        t_issued_s = (
            t_s
            if math.isfinite(t_s)
            else (state.t_s if state is not None and math.isfinite(state.t_s) else 0.0)
        )
    if gating.gate is not Gate.NONE:
        command = HapticCommand(
            0.0, Mode.WARNING, config.warning, float(t_issued_s), gating.band, gating.gate, None
        )
    else:
        display_n = min(max(magnitude_n, config.clip_min_n), config.force_max_pred_n)
        mode = Mode.NUMERIC if amplitude != 0.0 else Mode.IDLE
        command = HapticCommand(
            amplitude, mode, None, float(t_issued_s), gating.band, Gate.NONE, display_n
        )
    return MappingStep(command, new_state)
