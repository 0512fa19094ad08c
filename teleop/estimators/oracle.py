"""The oracle: the simulator's true contact force, with configurable noise, bias and delay.

force = max(true + bias_n + N(0, noise_std_n), 0) per instrument, sigma = sigma_n (default:
the noise std), withheld when force >= red_min_n (the perception guardrail's edge, 4.5 N);
`delay_s` delays its effect beyond the loop's latency. Seeded: the same seed gives the same
noise. With no noise, no bias and no delay it is the reference a trainee is scored against
and what the loop's own tests use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from teleop.errors import ConfigError
from teleop.estimators.base import Estimate, Estimator, FrameContext

__all__ = ["OracleConfig", "OracleEstimator"]


@dataclass(frozen=True)
class OracleConfig:
    """Noise std [N], bias [N], extra delay [s], reported sigma [N] (None: the noise std)."""

    noise_std_n: float = 0.0
    bias_n: float = 0.0
    delay_s: float = 0.0
    sigma_n: float | None = None
    red_min_n: float = 4.5

    def __post_init__(self) -> None:
        def check(name: str, lo: float, hi: float) -> None:
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and lo <= v <= hi):
                raise ConfigError(f"oracle.{name}", v, f"in [{lo:g}, {hi:g}]")

        check("noise_std_n", 0.0, 5.0)
        check("bias_n", -5.0, 5.0)
        check("delay_s", 0.0, 2.0)
        if self.sigma_n is not None:
            check("sigma_n", 0.0, 5.0)


class OracleEstimator(Estimator):
    """True force per instrument, perturbed as configured (see the module docstring)."""

    name = "oracle"
    needs_frame = False

    def __init__(self, config: OracleConfig | None = None, seed: int = 0) -> None:
        self.config = config or OracleConfig()
        self.delay_s = self.config.delay_s
        self.rng = np.random.default_rng([int(seed), 0x0A1C])

    def estimate(self, frame: np.ndarray | None, context: FrameContext) -> dict[str, Estimate]:
        cfg = self.config
        sigma = cfg.noise_std_n if cfg.sigma_n is None else cfg.sigma_n
        out = {}
        for side, true_n in context.force_true_n.items():
            noise = self.rng.normal(0.0, cfg.noise_std_n) if cfg.noise_std_n > 0 else 0.0
            f = max(float(true_n) + cfg.bias_n + noise, 0.0)
            out[side] = Estimate(f, float(sigma), context.t_exposure_s, f >= cfg.red_min_n)
        return out
