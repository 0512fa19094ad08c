"""Frame preprocessing for inference and training: check, resize to the input size, scale to [0, 1].

Accepted frames: RGB (H, W, 3), uint8 (0..255) or float32/float64 already in [0, 1]. Anything
else, and any NaN/inf, raises a specific error: an estimate is never made from a bad frame.
"""

from __future__ import annotations

import cv2
import numpy as np

from perception.errors import ImageFormatError, InvalidConfig, NonFiniteFrame

__all__ = ["check_frame", "preprocess_frame", "resize_rgb"]

_EXPECTED = "RGB (H, W, 3) of dtype uint8, or float32/float64 in [0, 1]"


def check_frame(frame: object, source: str = "frame") -> np.ndarray:
    """The frame as an ndarray after shape/dtype/finiteness checks (no copy)."""
    if not isinstance(frame, np.ndarray):
        raise ImageFormatError(source, (), type(frame).__name__, _EXPECTED)
    if frame.ndim != 3 or frame.shape[2] != 3 or frame.shape[0] < 1 or frame.shape[1] < 1:
        raise ImageFormatError(source, frame.shape, str(frame.dtype), _EXPECTED)
    if frame.dtype == np.uint8:
        return frame
    if frame.dtype not in (np.float32, np.float64):
        raise ImageFormatError(source, frame.shape, str(frame.dtype), _EXPECTED)
    bad = int(np.count_nonzero(~np.isfinite(frame)))
    if bad:
        raise NonFiniteFrame(source, bad)
    lo, hi = float(frame.min()), float(frame.max())
    if lo < 0.0 or hi > 1.0:
        raise ImageFormatError(
            source, frame.shape, f"{frame.dtype} in [{lo:.3g}, {hi:.3g}]", _EXPECTED
        )
    return frame


def resize_rgb(image: np.ndarray, size_px: int) -> np.ndarray:
    """Square resize (area filter when shrinking, linear when enlarging); dtype kept."""
    if size_px < 16:
        raise InvalidConfig("size_px", size_px, ">= 16")
    h, w = image.shape[:2]
    if (h, w) == (size_px, size_px):
        return image
    interp = cv2.INTER_AREA if h > size_px or w > size_px else cv2.INTER_LINEAR
    return cv2.resize(image, (size_px, size_px), interpolation=interp)


def preprocess_frame(frame: object, size_px: int, source: str = "frame") -> np.ndarray:
    """Checked frame -> float32 (3, S, S) in [0, 1], C-contiguous (the network's input)."""
    img = check_frame(frame, source)
    if img.dtype == np.uint8:
        out = resize_rgb(img, size_px).astype(np.float32) * np.float32(1.0 / 255.0)
    else:
        out = resize_rgb(img.astype(np.float32, copy=False), size_px)
    return np.ascontiguousarray(out.transpose(2, 0, 1))
