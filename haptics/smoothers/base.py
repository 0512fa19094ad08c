"""The interface every smoother of the force estimates implements."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

__all__ = ["Smoother"]


@runtime_checkable
class Smoother(Protocol):
    """Smooths a stream of force estimates arriving at increasing time stamps.

    update(force_n [N], sigma_n [N], t_s [s]) -> smoothed force [N] (NaN until the first
    valid sample). A NaN/inf force, or a NaN/inf/negative sigma, is a missing sample; a
    time stamp not later than the last accepted one is ignored (the last output returned).
    """

    def update(self, force_n: float, sigma_n: float, t_s: float) -> float: ...

    def reset(self) -> None: ...
