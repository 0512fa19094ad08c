"""The shipped CNN (perception's ForceEstimator) looking where each tip is.

Per estimation frame the loop hands over each tip's `TipView` (its pixel through the
endoscope's lens, whether the camera sees it, the image scale at its depth: the camera model
the training labels were made with); the estimator crops the region of interest the
checkpoint was trained on around each visible tip and runs the crops as one batch
(preprocess -> backbone -> MC-dropout head -> calibrated sigma -> guardrails). A tip out of
view or occluded gives Unknown (NaN, withheld), never a number. torch is imported when the
estimator is built, not before.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from teleop.errors import CheckpointNotFound, ConfigError
from teleop.estimators.base import Estimate, Estimator, FrameContext

__all__ = ["CnnEstimator", "tip_views", "to_estimate"]


def tip_views(context: FrameContext):
    """The context's tip views; a context without them (no camera model) is an error."""
    if context.tip_views is None:
        raise ConfigError("context.tip_views", None, "each tip's TipView (the loop's camera)")
    return context.tip_views


def to_estimate(e, t_exposure_s: float) -> Estimate:
    """perception's guarded ForceEstimate -> the loop's Estimate (NaN force: tip not seen)."""
    force = float(e.force_n)
    return Estimate(force, float(e.sigma_n), t_exposure_s, bool(e.withheld), math.isfinite(force))


class CnnEstimator(Estimator):
    """CNN estimates per instrument from regions of interest (see the module docstring)."""

    name = "cnn"
    needs_frame = True

    def __init__(
        self,
        checkpoint: str | os.PathLike | None = None,
        *,
        seed: int = 0,
        backend: str = "auto",
        test_time_mirror: bool | None = None,
    ) -> None:
        from perception.errors import PerceptionError
        from perception.runtime.estimator import ForceEstimator
        from perception.runtime.shipped import SHIPPED_CHECKPOINT

        path = Path(checkpoint) if checkpoint is not None else SHIPPED_CHECKPOINT
        if not path.is_file():
            raise CheckpointNotFound(str(path))
        try:
            self.model = ForceEstimator.from_checkpoint(
                path, backend, seed=seed, threads=1, test_time_mirror=test_time_mirror
            )
        except PerceptionError as exc:
            raise CheckpointNotFound(str(path), str(exc)) from None
        self.checkpoint = path
        self.size_px = self.model.size_px

    def estimate(self, frame: np.ndarray | None, context: FrameContext) -> dict[str, Estimate]:
        t = context.t_exposure_s
        if frame is None:
            return {side: Estimate.unknown(t) for side in context.tips_w}
        out = self.model.estimate_tips(frame, tip_views(context), t)
        return {side: to_estimate(out[side], t) for side in context.tips_w}
