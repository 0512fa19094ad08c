"""The paper's two classical baselines (section 3): least squares on hand-made image features.

Features per image: mean and standard deviation of R, G, B (0..1) and the Canny edge density
(fraction of edge pixels, thresholds 100/200 on the grey image) = 7 numbers. Linear: force =
w . [1, x]; second-order polynomial: [1, x, x_i x_j (i <= j)] = 36 terms. Features are
standardised on the training part; the fit is `numpy.linalg.lstsq` (minimum-norm).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from perception.errors import InvalidConfig
from perception.runtime.preprocess import resize_rgb

__all__ = ["BASELINES", "FEATURE_NAMES", "LeastSquaresBaseline", "fit_baseline", "image_features"]

FEATURE_NAMES = ("mean_r", "mean_g", "mean_b", "std_r", "std_g", "std_b", "edge_density")
BASELINES = {"linear": 1, "polynomial2": 2}


def image_features(image_rgb_uint8: np.ndarray, size_px: int = 128) -> np.ndarray:
    """7 features of one RGB uint8 image, computed at `size_px` (so edges are scale-stable)."""
    img = resize_rgb(image_rgb_uint8, size_px)
    x = img.reshape(-1, 3).astype(np.float64) / 255.0
    edges = cv2.Canny(cv2.cvtColor(img, cv2.COLOR_RGB2GRAY), 100, 200)
    return np.concatenate([x.mean(0), x.std(0), [np.count_nonzero(edges) / edges.size]])


def _design(z: np.ndarray, degree: int) -> np.ndarray:
    cols = [np.ones(len(z)), *z.T]
    if degree == 2:
        n = z.shape[1]
        cols += [z[:, i] * z[:, j] for i in range(n) for j in range(i, n)]
    return np.column_stack(cols)


@dataclass(frozen=True)
class LeastSquaresBaseline:
    """A fitted baseline: feature standardisation, degree (1 or 2) and coefficients."""

    degree: int
    mean: np.ndarray
    scale: np.ndarray
    coef: np.ndarray

    def predict(self, features: np.ndarray) -> np.ndarray:
        """Forces (N,) [N] from features (N, 7)."""
        z = (np.asarray(features, np.float64) - self.mean) / self.scale
        return _design(z, self.degree) @ self.coef


def fit_baseline(features: np.ndarray, force_n: np.ndarray, degree: int) -> LeastSquaresBaseline:
    """Least-squares fit of force [N] on features (N, 7) with polynomial `degree` 1 or 2."""
    if degree not in (1, 2):
        raise InvalidConfig("degree", degree, "1 (linear) or 2 (second-order polynomial)")
    x = np.asarray(features, np.float64)
    mean = x.mean(0)
    scale = np.where(x.std(0) > 1e-12, x.std(0), 1.0)
    a = _design((x - mean) / scale, degree)
    coef, *_ = np.linalg.lstsq(a, np.asarray(force_n, np.float64), rcond=None)
    return LeastSquaresBaseline(degree, mean, scale, coef)
