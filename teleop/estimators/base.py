"""The estimator interface: one force estimate per instrument from one endoscope frame.

The loop calls `estimate` on every `every`-th frame (10: 6 Hz at 60 FPS) with what it knows
at the frame's state: the rendered frame (None when the estimator does not need one), the
frame's mid-exposure time, where each tip is (world frame) and where the camera is, and the
simulator's true force per instrument (only the oracle may read it). An estimate takes
effect at t_exposure_s + the loop's modelled latency + the estimator's own `delay_s`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from perception.runtime.roi import TipView

__all__ = ["ESTIMATORS", "Estimate", "Estimator", "FrameContext"]

ESTIMATORS = ("cnn", "oracle")
"""The estimator names a run can choose (`--estimator`)."""


class Estimate(NamedTuple):
    """One instrument's estimate: force [N] (NaN = Unknown, never a number), sigma [N],
    mid-exposure time [s], whether the number is withheld (High/Unknown) and whether the
    tip was in view."""

    force_n: float
    sigma_n: float
    t_exposure_s: float
    withheld: bool
    in_view: bool = True

    @classmethod
    def unknown(cls, t_exposure_s: float) -> Estimate:
        """The tip is out of view: Unknown, withheld."""
        return cls(math.nan, math.nan, float(t_exposure_s), True, False)


class FrameContext(NamedTuple):
    """What the loop knows at a frame's state (world frame, SI units)."""

    t_exposure_s: float
    tips_w: Mapping[str, np.ndarray]
    """Measured tip positions (3,) [m] by side."""
    T_world_camera: np.ndarray
    """Pose of the endoscope camera (optical axis -z, image up +y), (4, 4) [m]."""
    fovy_deg: float
    force_true_n: Mapping[str, float]
    """The simulator's tip-tissue contact force magnitude [N] by side."""
    tip_views: Mapping[str, TipView] | None = None
    """Each tip in the rendered frame (perception.runtime.roi.TipView: pixel, visibility
    through the lens and past the other instrument, image scale), when a frame is rendered."""


class Estimator(ABC):
    """Frames in, one Estimate per instrument out."""

    name: str = ""
    needs_frame: bool = True
    """False: the loop renders nothing for it (the oracle)."""
    delay_s: float = 0.0
    """Extra delay [s] on top of the loop's latency (the oracle's configurable delay)."""

    @abstractmethod
    def estimate(self, frame: np.ndarray | None, context: FrameContext) -> dict[str, Estimate]: ...

    def close(self) -> None:  # noqa: B027 (optional hook)
        """Release what the estimator holds (nothing by default)."""
