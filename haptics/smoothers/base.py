"""The interface every smoother of the force estimates implements."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

__all__ = ["Smoother"]


@runtime_checkable
class Smoother(Protocol):
    """Smooths a stream of force estimates arriving at increasing time stamps.

    update(force_n [N], sigma_n [N], t_s [s]) -> smoothed force [N] (NaN until the first
    valid sample, finite after it). A NaN/inf force is a missing sample (the Kalman filter
    also takes a NaN/inf/negative sigma as one; the mean and the pass-through ignore sigma,
    and HapticMapper hands every estimate the INVALID gate rejects over as missing); a
    time stamp not later than the last accepted one is ignored (the last output returned).
    """

    def update(self, force_n: float, sigma_n: float, t_s: float) -> float: ...

    def reset(self) -> None: ...
