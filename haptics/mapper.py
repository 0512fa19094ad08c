"""HapticMapper: the stateful wrapper that runs smoother + map_force on a stream of estimates."""

from __future__ import annotations

import math

from haptics.bands import Gate, as_float, classify
from haptics.command import ForceEstimateLike, HapticCommand
from haptics.config import HapticConfig
from haptics.laws import steps_to_90_percent
from haptics.mapping import FilterState, check_estimate, map_force
from haptics.smoothers import Smoother, make_smoother

__all__ = ["HapticMapper", "step_lag_bound_s"]


class HapticMapper:
    """Estimates in, commands out: clip (0-5 N) -> smoother -> map_force.

    The force is clipped to [clip_min_n, force_max_pred_n] before the smoother, so one
    outlier cannot dominate the mean for `window` updates; gating still judges the raw value.
    An estimate the INVALID gate rejects (force NaN/inf or below force_min_valid_n, sigma
    NaN/inf/negative) reaches the smoother as a missing sample.
    Stale (duplicate or out-of-order) estimates skip the smoother and the filter (see
    haptics.mapping). The constructor opens nothing; reset() forgets all history.
    """

    def __init__(self, config: HapticConfig | None = None) -> None:
        self.config = config or HapticConfig()
        self.smoother: Smoother = make_smoother(self.config.smoother)
        self.state: FilterState | None = None
        self._smoothed_n = math.nan

    def reset(self) -> None:
        self.smoother.reset()
        self.state = None
        self._smoothed_n = math.nan

    def update(self, estimate: ForceEstimateLike, t_issued_s: float | None = None) -> HapticCommand:
        """The command for one estimate (force_n [N], sigma_n [N], t_exposure_s [s])."""
        check_estimate(estimate)
        cfg = self.config
        t_s = as_float(estimate.t_exposure_s)
        fresh = math.isfinite(t_s) and (self.state is None or t_s > self.state.t_s)
        if fresh:
            force_n = as_float(estimate.force_n)
            sigma_n = as_float(estimate.sigma_n)
            if classify(force_n, sigma_n, cfg, t_s).gate is Gate.INVALID:
                # out of range or no valid sigma: a missing sample, not a number to average
                force_n = math.nan
            else:
                force_n = min(max(force_n, cfg.clip_min_n), cfg.force_max_pred_n)
            self._smoothed_n = self.smoother.update(force_n, sigma_n, t_s)
        step = map_force(
            estimate, cfg, self.state, smoothed_force_n=self._smoothed_n, t_issued_s=t_issued_s
        )
        self.state = step.state
        return step.command


def step_lag_bound_s(config: HapticConfig) -> float | None:
    """Upper bound [s] on the time a step in the estimate takes to reach 90 % of its command,
    at the nominal cadence update_rate_hz, counted from the first estimate after the step.

    The mean of `window` samples reaches the new value after window - 1 further updates;
    from then the first-order stage sees a constant input and needs steps_to_90_percent
    more updates (whatever the dead band and saturation, since its input is then constant).
    None for the Kalman smoother, whose lag depends on q and sigma (see haptics.bench).
    """
    dt_s = 1.0 / config.update_rate_hz
    kind = config.smoother.kind
    if kind == "kalman":
        return None
    fir_updates = config.smoother.window - 1 if kind == "mean" else 0
    iir_updates = steps_to_90_percent(dt_s, config.tau_s)
    # the first update after the step is at t = 0, so n updates end at (n - 1) * dt
    # (iir_updates >= 1, so the bound is >= 0)
    return (fir_updates + iir_updates - 1) * dt_s
