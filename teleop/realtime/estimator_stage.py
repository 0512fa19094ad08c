"""The loop's estimators as real-time EstimatorStages, timed in two parts.

`CnnStage`: the shipped CNN as `teleop.estimators.cnn.CnnEstimator` runs it (each tip
projected into the frame, its region of interest cropped, both crops one batch), split so
that the inference worker can time `preprocess` (projection, crops, resize and scaling) and
`network` (backbone, MC-dropout head, guardrails) apart. `WholeStage`: any other estimator
(the oracle) called in one piece, as `network`.

Estimates carry the frame's wall-clock exposure time (the haptic mapping filters and the
watchdog judges age on the wall clock).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from robot.geometry import SIDES
from teleop.estimators.base import Estimate, Estimator, FrameContext
from teleop.estimators.cnn import CnnEstimator
from teleop.estimators.roi import crop_roi, project_point, roi_half_px
from teleop.realtime.frame import CapturedFrame

__all__ = ["CnnStage", "WholeStage", "estimator_stage"]


def _context(frame: CapturedFrame) -> FrameContext:
    ctx: FrameContext = frame.truth["context"]
    return ctx._replace(t_exposure_s=frame.t_exposure_s)


class WholeStage:
    """An estimator called as one piece (its time counts as `network`)."""

    def __init__(self, estimator: Estimator) -> None:
        self.estimator = estimator

    @property
    def sides(self) -> tuple[str, ...]:
        return tuple(SIDES)

    def preprocess(self, frame: CapturedFrame) -> Any:
        return frame.image if self.estimator.needs_frame else None

    def infer(self, prepared: Any, frame: CapturedFrame) -> Mapping[str, Estimate]:
        return self.estimator.estimate(prepared, _context(frame))


class CnnStage:
    """CnnEstimator's per-tip crops and batch, in two timed parts."""

    def __init__(self, estimator: CnnEstimator) -> None:
        self.estimator = estimator
        self.model = estimator.model

    @property
    def sides(self) -> tuple[str, ...]:
        return tuple(SIDES)

    def preprocess(self, frame: CapturedFrame) -> tuple[list[str], np.ndarray | None]:
        from perception.runtime.preprocess import preprocess_frame

        ctx = _context(frame)
        image = frame.image
        size = image.shape[0]
        sides, crops = [], []
        for side, tip in ctx.tips_w.items():
            p = project_point(ctx.T_world_camera, ctx.fovy_deg, size, tip)
            if not p.in_view:
                continue
            half = roi_half_px(p.depth_m, ctx.fovy_deg, size, self.estimator.roi_half_width_m)
            crop = crop_roi(image, p.col_px, p.row_px, half)
            crops.append(preprocess_frame(crop, self.model.size_px, source=f"roi {side}"))
            sides.append(side)
        return sides, (np.stack(crops) if crops else None)

    def infer(
        self, prepared: tuple[list[str], np.ndarray | None], frame: CapturedFrame
    ) -> Mapping[str, Estimate]:
        from perception.runtime.guardrails import apply_guardrails
        from perception.runtime.uncertainty import mc_head

        ctx = _context(frame)
        t = ctx.t_exposure_s
        sides, batch = prepared
        out = {side: Estimate.unknown(t) for side in ctx.tips_w}
        if batch is not None:
            m = self.model
            res = mc_head(m.embed(batch), m.head, m.mc_samples, m.rng, m.head_engine)
            for side, f, s in zip(sides, res.force_n, res.sigma_n, strict=True):
                g = apply_guardrails(f, s, t, m.guardrails)
                out[side] = Estimate(float(g.force_n), float(g.sigma_n), t, bool(g.withheld))
        return out


def estimator_stage(estimator: Estimator) -> CnnStage | WholeStage:
    """The stage for a loop estimator: split for the CNN, whole for the others."""
    if isinstance(estimator, CnnEstimator):
        return CnnStage(estimator)
    return WholeStage(estimator)
