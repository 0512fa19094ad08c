"""The OF-2 comparator's 4th input channel: per-pixel optical-flow magnitude (the study's
section 3.2: two consecutive frames, Farneback flow, its magnitude beside RGB).

Causal: frame k's channel is the flow from the previous frame of its track (the same
sequence and instrument; perception.data.dataset.FrameRecord.track_id) to frame k, both cut at
frame k's ROI, so the channel shows how the tissue moved under a window that stays put. The
first frame of a track has none (zero). Stored as uint8 at FLOW_PX_PER_LEVEL px per level, so
it rides with the RGB crop through the same cache and geometric augmentation (a magnitude is
unchanged by a mirror and turns with the image under a rotation).
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise

import cv2
import numpy as np

__all__ = ["FLOW_PX_PER_LEVEL", "farneback_magnitude", "flow_uint8", "previous_in_track"]

FLOW_PX_PER_LEVEL = 1.0 / 32.0
"""Flow magnitude [px] per uint8 level: 0-8 px of motion between frames, 1/32 px steps (at
the data set's 7.5 Hz a 64 px crop of a pressing tip moves well under 8 px)."""


def farneback_magnitude(prev_grey: np.ndarray, grey: np.ndarray) -> np.ndarray:
    """Per-pixel flow magnitude [px] between two grey uint8 frames (OpenCV Farneback)."""
    flow = cv2.calcOpticalFlowFarneback(prev_grey, grey, None, 0.5, 3, 9, 3, 5, 1.1, 0)
    return np.hypot(flow[..., 0], flow[..., 1])


def flow_uint8(prev_rgb: np.ndarray | None, rgb: np.ndarray) -> np.ndarray:
    """The flow channel (H, W) uint8 from `prev_rgb` to `rgb` (RGB uint8, the same shape);
    zero without a previous frame."""
    if prev_rgb is None:
        return np.zeros(rgb.shape[:2], np.uint8)
    mag = farneback_magnitude(
        cv2.cvtColor(prev_rgb, cv2.COLOR_RGB2GRAY), cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    )
    return np.clip(np.rint(mag / FLOW_PX_PER_LEVEL), 0, 255).astype(np.uint8)


def previous_in_track(records: Sequence) -> list[int | None]:
    """For every record, the index of the record before it in time on its track (None for
    a track's first)."""
    by_track: dict[str, list[int]] = {}
    for i, r in enumerate(records):
        by_track.setdefault(r.track_id, []).append(i)
    prev: list[int | None] = [None] * len(records)
    for idx in by_track.values():
        idx.sort(key=lambda i: records[i].t_s)
        for a, b in pairwise(idx):
            prev[b] = a
    return prev
