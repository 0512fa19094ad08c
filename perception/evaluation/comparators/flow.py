"""Optical-flow statistics per frame (the study's Flow + Ridge comparator), causal.

For each frame of a sequence (in time order): Farneback flow from the previous frame (grey,
at `size_px`); its magnitude's mean and 95th percentile [px/frame]; and the band power of the
mean magnitude over the last `window_s` (Hann window, mean removed) in 0-2 Hz and 2-5 Hz
(capped at the Nyquist rate: 3.75 Hz at the data set's 7.5 Hz, 3 Hz at the loop's 6 Hz).
The first frame of a sequence has zero flow. Nothing from later frames is used.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from perception.data.flow_channel import farneback_magnitude
from perception.runtime.preprocess import resize_rgb

__all__ = ["FLOW_FEATURES", "flow_features"]

FLOW_FEATURES = ("flow_mean_px", "flow_p95_px", "band_0_2hz", "band_2_5hz")


def _grey(image: np.ndarray, size_px: int) -> np.ndarray:
    return cv2.cvtColor(resize_rgb(image, size_px), cv2.COLOR_RGB2GRAY)


def _band_powers(series: np.ndarray, rate_hz: float) -> tuple[float, float]:
    if series.size < 4:
        return 0.0, 0.0
    x = (series - series.mean()) * np.hanning(series.size)
    power = np.abs(np.fft.rfft(x)) ** 2 / series.size
    freq = np.fft.rfftfreq(series.size, 1.0 / rate_hz)
    low = float(power[(freq > 0) & (freq <= 2.0)].sum())
    high = float(power[(freq > 2.0) & (freq <= 5.0)].sum())
    return low, high


def flow_features(
    images: Sequence[np.ndarray], t_s: Sequence[float], size_px: int = 128, window_s: float = 1.0
) -> np.ndarray:
    """(n, 4) features of one sequence's frames given in time order (see module docstring)."""
    t = np.asarray(t_s, np.float64)
    rate = 1.0 / float(np.median(np.diff(t))) if t.size > 1 else 6.0
    out = np.zeros((len(images), len(FLOW_FEATURES)))
    means = np.zeros(len(images))
    prev = None
    for k, img in enumerate(images):
        grey = _grey(img, size_px)
        if prev is not None:
            mag = farneback_magnitude(prev, grey)
            means[k] = float(mag.mean())
            out[k, 0], out[k, 1] = means[k], float(np.percentile(mag, 95))
        window = means[max(0, k - round(window_s * rate) + 1) : k + 1]
        out[k, 2:] = _band_powers(window, rate)
        prev = grey
    return out
