"""The shipped CNN (perception's ForceEstimator) looking where each tip is.

Per estimation frame: project each tip into the rendered endoscope image
(teleop.estimators.roi), crop the region of interest around it (the bench data set's
framing), and run both crops as one batch through the estimator (preprocess -> backbone ->
MC-dropout head -> guardrails). A tip out of view gives Unknown (NaN, withheld), never a
number. torch is imported when the estimator is built, not before.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from teleop.errors import CheckpointNotFound
from teleop.estimators.base import Estimate, Estimator, FrameContext
from teleop.estimators.roi import BENCH_ROI_HALF_WIDTH_M, crop_roi, project_point, roi_half_px

__all__ = ["CnnEstimator"]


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
        roi_half_width_m: float = BENCH_ROI_HALF_WIDTH_M,
    ) -> None:
        from perception.errors import PerceptionError
        from perception.runtime.estimator import ForceEstimator
        from perception.runtime.shipped import SHIPPED_CHECKPOINT

        path = Path(checkpoint) if checkpoint is not None else SHIPPED_CHECKPOINT
        if not path.is_file():
            raise CheckpointNotFound(str(path))
        try:
            self.model = ForceEstimator.from_checkpoint(path, backend, seed=seed, threads=1)
        except PerceptionError as exc:
            raise CheckpointNotFound(str(path), str(exc)) from None
        self.checkpoint = path
        self.roi_half_width_m = float(roi_half_width_m)
        self.size_px = self.model.size_px

    def estimate(self, frame: np.ndarray | None, context: FrameContext) -> dict[str, Estimate]:
        if frame is None:
            return {side: Estimate.unknown(context.t_exposure_s) for side in context.tips_w}
        size = frame.shape[0]
        crops, sides = [], []
        out: dict[str, Estimate] = {}
        for side, tip in context.tips_w.items():
            p = project_point(context.T_world_camera, context.fovy_deg, size, tip)
            if not p.in_view:
                out[side] = Estimate.unknown(context.t_exposure_s)
                continue
            half = roi_half_px(p.depth_m, context.fovy_deg, size, self.roi_half_width_m)
            crops.append(crop_roi(frame, p.col_px, p.row_px, half))
            sides.append(side)
        if crops:
            ests = self.model.estimate_batch(crops, [context.t_exposure_s] * len(crops))
            for side, e in zip(sides, ests, strict=True):
                out[side] = Estimate(
                    float(e.force_n), float(e.sigma_n), context.t_exposure_s, bool(e.withheld)
                )
        return {side: out[side] for side in context.tips_w}
