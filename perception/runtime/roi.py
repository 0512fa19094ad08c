"""Regions of interest around each instrument tip: one crop per tip, cut from the full frame.

The loop knows where each tip is (its kinematics and the camera model) and hands the
estimator a `TipView` per instrument: the tip's projected pixel position (u right, v down
[px], pixel centres at integers as robot.sim.optics.project_point gives them), whether it is
visible, and
the image scale at the tip's depth (`px_per_m` = focal length [px] / depth [m]). The ROI is
a square of 2 x `half_width_m` of tissue at the tip's depth (so the dent has the same size
in the crop wherever the camera module is), centred on the tip and resized (area filter) to
the network's input size; where it reaches past the frame the missing pixels are black (as an
endoscope's dark surround), so the tip stays at the crop's centre. The default half width
is the bench views' framing (cameras ~35 mm from the contact, 70 deg field): what a model
trained on whole bench frames saw. Training crops recorded frames with this same function.

A tip that is not visible, projects outside the frame, or has a non-finite position has no
crop: `tip_status` says why, and the estimator reports it as Unknown, never a number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import NamedTuple

import cv2
import numpy as np

from perception.errors import InvalidConfig
from perception.runtime.preprocess import resize_rgb

__all__ = [
    "BENCH_ROI_HALF_WIDTH_M",
    "RoiConfig",
    "TipStatus",
    "TipView",
    "crop_roi",
    "roi_side_px",
    "tip_status",
]

BENCH_ROI_HALF_WIDTH_M = 0.035 * math.tan(math.radians(35.0))
"""Half the field of the bench views at the contact [m] (~24.5 mm)."""


class TipView(NamedTuple):
    """Where an instrument tip is in the frame [px], whether the camera sees it, and the image
    scale at its depth [px/m] (focal length [px] / distance along the optical axis [m])."""

    u_px: float
    v_px: float
    visible: bool = True
    px_per_m: float = math.nan


class TipStatus(StrEnum):
    """Whether a tip can be estimated; anything but OK gives an Unknown estimate."""

    OK = "ok"
    NOT_VISIBLE = "not_visible"  # occluded (its own shaft, the other instrument, ...)
    OUT_OF_VIEW = "out_of_view"  # projects outside the frame or behind the lens
    NO_POSITION = "no_position"  # position or image scale not finite (or scale <= 0)


@dataclass(frozen=True)
class RoiConfig:
    """Half width of the ROI at the tip's depth [m]."""

    half_width_m: float = BENCH_ROI_HALF_WIDTH_M

    def __post_init__(self) -> None:
        if not 0.002 <= self.half_width_m <= 0.1:
            raise InvalidConfig("half_width_m", self.half_width_m, "in [0.002, 0.1] m")


def roi_side_px(tip: TipView, config: RoiConfig) -> int:
    """ROI side [px] for a tip: 2 x half width [m] x image scale [px/m], at least 8 px."""
    return max(8, round(2.0 * config.half_width_m * float(tip.px_per_m)))


def tip_status(tip: TipView, frame_shape: tuple[int, ...]) -> TipStatus:
    """OK when the tip is visible and its pixel lies inside a frame of shape (H, W, ...)
    (pixel centres at integers: the frame spans -0.5 .. W - 0.5)."""
    u, v, scale = float(tip.u_px), float(tip.v_px), float(tip.px_per_m)
    if not (math.isfinite(u) and math.isfinite(v) and math.isfinite(scale) and scale > 0):
        return TipStatus.NO_POSITION
    if not (-0.5 <= u < frame_shape[1] - 0.5 and -0.5 <= v < frame_shape[0] - 0.5):
        return TipStatus.OUT_OF_VIEW
    return TipStatus.OK if tip.visible else TipStatus.NOT_VISIBLE


def crop_roi(frame: np.ndarray, u_px: float, v_px: float, side_px: int, out_px: int) -> np.ndarray:
    """The `side_px` square centred on (u, v) of an (H, W, 3) frame, resized to `out_px`.

    Pixels beyond the frame are 0 (black). Same dtype as the frame.
    """
    if side_px < 1:
        raise InvalidConfig("side_px", side_px, ">= 1")
    h, w = frame.shape[:2]
    # pixel centres at integers: the crop's centre, (side - 1) / 2, falls on the tip
    x0 = math.floor(u_px - (side_px - 1) / 2.0 + 0.5)
    y0 = math.floor(v_px - (side_px - 1) / 2.0 + 0.5)
    x1, y1 = x0 + side_px, y0 + side_px
    inner = frame[max(y0, 0) : min(y1, h), max(x0, 0) : min(x1, w)]
    if inner.size == 0:  # the square misses the frame altogether
        return np.zeros((out_px, out_px, 3), frame.dtype)
    if inner.shape[:2] != (side_px, side_px):
        top, left = max(0, -y0), max(0, -x0)
        bottom, right = side_px - top - inner.shape[0], side_px - left - inner.shape[1]
        inner = cv2.copyMakeBorder(
            np.ascontiguousarray(inner), top, bottom, left, right, cv2.BORDER_CONSTANT, value=0
        )
    return resize_rgb(np.ascontiguousarray(inner), out_px)
