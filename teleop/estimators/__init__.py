"""Force estimators behind one interface: `cnn` (the shipped model) and `oracle` (truth)."""

from teleop.estimators.base import ESTIMATORS, Estimate, Estimator, FrameContext
from teleop.estimators.factory import make_estimator
from teleop.estimators.oracle import OracleConfig, OracleEstimator

__all__ = [
    "ESTIMATORS",
    "Estimate",
    "Estimator",
    "FrameContext",
    "OracleConfig",
    "OracleEstimator",
    "make_estimator",
]
