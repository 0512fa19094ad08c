"""Smoothers of the force-estimate stream (one per file) and the factory for a config."""

from haptics.config import SmootherConfig
from haptics.smoothers.base import Smoother
from haptics.smoothers.kalman import KalmanSmoother
from haptics.smoothers.mean import MeanSmoother
from haptics.smoothers.passthrough import PassThrough

__all__ = ["KalmanSmoother", "MeanSmoother", "PassThrough", "Smoother", "make_smoother"]


def make_smoother(config: SmootherConfig) -> Smoother:
    """The smoother a SmootherConfig names ("mean", "kalman" or "none")."""
    if config.kind == "mean":
        return MeanSmoother(config.window)
    if config.kind == "kalman":
        return KalmanSmoother(config)
    return PassThrough()
