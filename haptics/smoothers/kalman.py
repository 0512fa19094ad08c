"""A Kalman smoother of the force estimates (filterpy), weighing each sample by its sigma.

Models (SmootherConfig.kalman_model):
- "constant_velocity": state [F, dF/dt], F_k = F + dt * dF/dt; continuous white-acceleration
  noise of spectral density q [N^2/s^3] (Q from filterpy's Q_continuous_white_noise).
- "random_walk": state [F]; white noise on dF/dt of spectral density q [N^2/s], Q = q dt.
Measurement: z = F with R = max(sigma, sigma_floor_n)^2, so an uncertain estimate moves the
state less. A missing sample (NaN/inf force, NaN/inf/negative sigma) runs the prediction only,
so the output coasts on the model and its variance grows. The filter starts at the first
valid sample (F = z, dF/dt = 0) with no start-up transient, and starts again there after a
gap longer than MAX_GAP_S. A sigma above MAX_SIGMA_N carries no information, and a force
beyond +-MAX_FORCE_N is no measurement (its residual would overflow): both are missing.
"""

from __future__ import annotations

import math

import numpy as np
from filterpy.common import Q_continuous_white_noise
from filterpy.kalman import KalmanFilter

from haptics.config import SmootherConfig

__all__ = ["MAX_FORCE_N", "MAX_GAP_S", "MAX_SIGMA_N", "KalmanSmoother"]

MAX_GAP_S = 60.0
MAX_SIGMA_N = 1e6
MAX_FORCE_N = 1e6


class KalmanSmoother:
    """Kalman filter on the force estimate stream; output is the posterior force [N]."""

    def __init__(self, config: SmootherConfig | None = None) -> None:
        self.config = config or SmootherConfig(kind="kalman")
        self._cv = self.config.kalman_model == "constant_velocity"
        self.reset()

    def reset(self) -> None:
        dim = 2 if self._cv else 1
        self._kf = KalmanFilter(dim_x=dim, dim_z=1)
        self._kf.H = np.zeros((1, dim))
        self._kf.H[0, 0] = 1.0
        self._started = False
        self._last_t_s = -math.inf
        self._last = math.nan

    @property
    def variance_n2(self) -> float:
        """Posterior variance of the force [N^2] (NaN before the first valid sample)."""
        return float(self._kf.P[0, 0]) if self._started else math.nan

    def _predict(self, dt_s: float) -> None:
        q = self.config.kalman_q
        if self._cv:
            F = np.array([[1.0, dt_s], [0.0, 1.0]])
            Q = Q_continuous_white_noise(dim=2, dt=dt_s, spectral_density=q)
        else:
            F, Q = np.eye(1), np.array([[q * dt_s]])
        self._kf.predict(F=F, Q=Q)

    def update(self, force_n: float, sigma_n: float, t_s: float) -> float:
        """Smoothed force [N] after the estimate force_n [N] +- sigma_n [N] at t_s [s]."""
        if not (math.isfinite(t_s) and t_s > self._last_t_s):
            return self._last
        valid = abs(force_n) <= MAX_FORCE_N and 0.0 <= sigma_n <= MAX_SIGMA_N
        r_n2 = max(sigma_n if valid else 0.0, self.config.sigma_floor_n) ** 2
        if self._started and t_s - self._last_t_s > MAX_GAP_S:
            self._started = False
        if not self._started:
            if not valid:
                self._last_t_s = t_s
                return self._last
            self._kf.x = np.zeros((self._kf.dim_x, 1))
            self._kf.x[0, 0] = force_n
            self._kf.P = np.eye(self._kf.dim_x) * self.config.kalman_init_rate_sigma_n_per_s**2
            self._kf.P[0, 0] = r_n2
            self._started = True
        else:
            self._predict(t_s - self._last_t_s)
            if valid:
                self._kf.update(np.array([[force_n]]), R=np.array([[r_n2]]))
        self._last_t_s = t_s
        self._last = float(self._kf.x[0, 0])
        return self._last
