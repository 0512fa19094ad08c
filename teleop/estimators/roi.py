"""Where a tip appears in the endoscope image, and the region of interest around it.

Pinhole model of MuJoCo's camera: optical axis -z, image up +y, vertical field of view
`fovy_deg`, square image of `size_px`; focal length f = (size / 2) / tan(fovy / 2) [px].
A point at camera coordinates (x, y, z), z < 0, lands at column size/2 + f x / -z and row
size/2 - f y / -z (pixel centres at half-integers).

The region of interest frames the tip as the bench data set's views frame theirs: a square
of half width `roi_half_width_m` at the tip's depth (the bench cameras sit ~35 mm from the
contact with a 70 deg field: ~24.5 mm half width), shifted to stay inside the image.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["BENCH_ROI_HALF_WIDTH_M", "Projection", "crop_roi", "project_point"]

BENCH_ROI_HALF_WIDTH_M = 0.035 * math.tan(math.radians(35.0))


class Projection(NamedTuple):
    """Image position [px] (column, row) and depth in front of the lens [m]."""

    col_px: float
    row_px: float
    depth_m: float
    in_view: bool


def project_point(
    T_world_camera: np.ndarray, fovy_deg: float, size_px: int, point_w: np.ndarray
) -> Projection:
    """Project a world point into the square image (see the module docstring)."""
    R, t = T_world_camera[:3, :3], T_world_camera[:3, 3]
    pc = R.T @ (np.asarray(point_w, dtype=float) - t)
    depth = -float(pc[2])
    if depth <= 1e-6:
        return Projection(math.nan, math.nan, depth, False)
    f = (size_px / 2) / math.tan(math.radians(fovy_deg) / 2)
    col = size_px / 2 + f * float(pc[0]) / depth
    row = size_px / 2 - f * float(pc[1]) / depth
    inside = 0.0 <= col < size_px and 0.0 <= row < size_px
    return Projection(col, row, depth, inside)


def roi_half_px(depth_m: float, fovy_deg: float, size_px: int, half_width_m: float) -> int:
    """Half width [px] of the region of interest at a depth (at least 8 px, at most half the
    image)."""
    f = (size_px / 2) / math.tan(math.radians(fovy_deg) / 2)
    return int(min(max(round(f * half_width_m / max(depth_m, 1e-6)), 8), size_px // 2))


def crop_roi(image: np.ndarray, col_px: float, row_px: float, half_px: int) -> np.ndarray:
    """The (2 half_px)^2 window centred on (col, row), shifted to lie inside the image."""
    h, w = image.shape[:2]
    size = 2 * half_px
    c0 = int(min(max(round(col_px) - half_px, 0), max(w - size, 0)))
    r0 = int(min(max(round(row_px) - half_px, 0), max(h - size, 0)))
    return image[r0 : r0 + size, c0 : c0 + size]
