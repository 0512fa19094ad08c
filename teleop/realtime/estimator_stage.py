"""The loop's estimators as real-time EstimatorStages, timed in two parts.

`CnnStage`: the shipped CNN as `teleop.estimators.cnn.CnnEstimator` runs it (each visible
tip's region of interest cropped, both crops one batch), split so that the inference worker
can time `preprocess` (crops, resize and scaling) and `network` (backbone, MC-dropout head,
calibrated sigma, guardrails) apart. `WholeStage`: any other estimator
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
from teleop.estimators.cnn import CnnEstimator, tip_views, to_estimate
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
        crops, _ = self.model.tip_crops(frame.image, tip_views(_context(frame)))
        sides = list(crops)
        batch = self.model.prepare([crops[s] for s in sides], "roi") if sides else None
        return sides, batch

    def infer(
        self, prepared: tuple[list[str], np.ndarray | None], frame: CapturedFrame
    ) -> Mapping[str, Estimate]:
        ctx = _context(frame)
        t = ctx.t_exposure_s
        sides, batch = prepared
        out = {side: Estimate.unknown(t) for side in ctx.tips_w}
        if batch is not None:
            guarded = self.model.guarded(batch, [t] * len(sides))
            out.update((side, to_estimate(g, t)) for side, g in zip(sides, guarded, strict=True))
        return out


def estimator_stage(estimator: Estimator) -> CnnStage | WholeStage:
    """The stage for a loop estimator: split for the CNN, whole for the others."""
    if isinstance(estimator, CnnEstimator):
        return CnnStage(estimator)
    return WholeStage(estimator)
