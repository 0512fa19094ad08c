"""Ridge regression on standardised features, its penalty chosen on the validation part."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from perception.errors import InvalidConfig

__all__ = ["ALPHAS", "Ridge", "fit_ridge", "fit_ridge_on_val"]

ALPHAS = (1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0, 1000.0)


@dataclass(frozen=True)
class Ridge:
    """force = b + w . (x - mean) / scale; `alpha` the L2 penalty on standardised features."""

    mean: np.ndarray
    scale: np.ndarray
    coef: np.ndarray
    intercept: float
    alpha: float

    def predict(self, features: np.ndarray) -> np.ndarray:
        """Forces (N,) [N] of features (N, k)."""
        z = (np.asarray(features, np.float64) - self.mean) / self.scale
        return z @ self.coef + self.intercept


def fit_ridge(features: np.ndarray, force_n: np.ndarray, alpha: float) -> Ridge:
    """Closed-form ridge: (Z'Z + alpha I) w = Z'(y - mean y), intercept unpenalised."""
    x = np.asarray(features, np.float64)
    y = np.asarray(force_n, np.float64)
    if x.ndim != 2 or x.shape[0] != y.shape[0] or x.shape[0] < 2:
        raise InvalidConfig("features", x.shape, f"(n >= 2, k) with n = len(force_n) = {len(y)}")
    if not alpha > 0:
        raise InvalidConfig("alpha", alpha, "> 0")
    mean = x.mean(0)
    scale = np.where(x.std(0) > 1e-12, x.std(0), 1.0)
    z = (x - mean) / scale
    ym = float(y.mean())
    coef = np.linalg.solve(z.T @ z + alpha * np.eye(z.shape[1]), z.T @ (y - ym))
    return Ridge(mean, scale, coef, ym, float(alpha))


def fit_ridge_on_val(
    x_train: np.ndarray,
    y_train: np.ndarray,
    x_val: np.ndarray,
    y_val: np.ndarray,
    alphas: Sequence[float] = ALPHAS,
) -> Ridge:
    """The ridge (fitted on train) whose alpha gives the lowest validation MAE."""
    fits = [fit_ridge(x_train, y_train, a) for a in alphas]
    maes = [float(np.mean(np.abs(np.clip(f.predict(x_val), 0, 5) - y_val))) for f in fits]
    return fits[int(np.argmin(maes))]
