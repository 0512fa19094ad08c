"""Tissue-mask and contact-patch features per frame (the study's Contour/Area + Ridge).

The tissue mask is the reddish, saturated part of the frame (HSV: hue within 25 deg of red,
saturation >= 60, value >= 30), opened to drop speckle; the instrument and the dark surround
are not tissue. The contact patch is a disc around the tip (radius 1/8 of the frame side;
the frame centre when the tip is unknown) and a ring around it (1/8 to 1/4). Features: tissue
area fraction, perimeter of its largest contour over the frame side, convexity (contour area
/ hull area), tool (grey) area fraction, and in the patch and the ring: mean grey intensity,
mean and standard deviation of HSV-V, tissue fraction; 12 numbers.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from perception.runtime.preprocess import resize_rgb

__all__ = ["CONTOUR_FEATURES", "contour_features", "tissue_mask"]

CONTOUR_FEATURES = (
    "tissue_area",
    "tissue_perimeter",
    "tissue_convexity",
    "tool_area",
    "patch_grey",
    "patch_v_mean",
    "patch_v_std",
    "patch_tissue",
    "ring_grey",
    "ring_v_mean",
    "ring_v_std",
    "ring_tissue",
)


def tissue_mask(hsv: np.ndarray) -> np.ndarray:
    """uint8 {0, 1} mask of tissue pixels of an HSV (OpenCV ranges) image."""
    h, s, v = hsv[..., 0].astype(np.int32), hsv[..., 1], hsv[..., 2]
    red = (h <= 12) | (h >= 168)  # OpenCV hue is degrees / 2
    mask = (red & (s >= 60) & (v >= 30)).astype(np.uint8)
    return cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))


def contour_features(
    image: np.ndarray, tip_uv_px: tuple[float, float] | None = None, size_px: int = 128
) -> np.ndarray:
    """12 features of one RGB uint8 frame; `tip_uv_px` in the frame's own pixels."""
    h0, w0 = image.shape[:2]
    img = resize_rgb(image, size_px)
    hsv = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)
    grey = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY).astype(np.float64)
    mask = tissue_mask(hsv)
    tool = ((hsv[..., 1] < 50) & (hsv[..., 2] >= 60)).astype(np.uint8)
    n = float(size_px * size_px)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    perim = convex = 0.0
    if contours:
        c = max(contours, key=cv2.contourArea)
        perim = cv2.arcLength(c, True) / size_px
        hull = cv2.contourArea(cv2.convexHull(c))
        convex = cv2.contourArea(c) / hull if hull > 0 else 0.0
    if tip_uv_px is not None and all(math.isfinite(x) for x in tip_uv_px):
        cu, cv_ = tip_uv_px[0] * size_px / w0, tip_uv_px[1] * size_px / h0
    else:
        cu = cv_ = size_px / 2.0
    yy, xx = np.mgrid[0:size_px, 0:size_px]
    r = np.hypot(xx + 0.5 - cu, yy + 0.5 - cv_)
    out = [float(mask.sum()) / n, perim, convex, float(tool.sum()) / n]
    v = hsv[..., 2].astype(np.float64)
    for sel in (r <= size_px / 8, (r > size_px / 8) & (r <= size_px / 4)):
        if not sel.any():
            out += [0.0, 0.0, 0.0, 0.0]
            continue
        out += [grey[sel].mean(), v[sel].mean(), v[sel].std(), float(mask[sel].mean())]
    return np.array(out, np.float64)
