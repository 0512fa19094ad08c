"""Pick an estimator by name (`--estimator cnn|oracle`)."""

from __future__ import annotations

import os

from teleop.errors import UnknownChoice
from teleop.estimators.base import ESTIMATORS, Estimator
from teleop.estimators.oracle import OracleConfig, OracleEstimator

__all__ = ["make_estimator"]


def make_estimator(
    name: str,
    *,
    seed: int = 0,
    checkpoint: str | os.PathLike | None = None,
    oracle: OracleConfig | None = None,
    test_time_mirror: bool | None = None,
) -> Estimator:
    """`cnn` on `checkpoint` (default: the shipped model; `test_time_mirror` None: as the
    checkpoint asks, False: without it, perception.runtime.estimator) or `oracle` with its
    config."""
    if name == "oracle":
        return OracleEstimator(oracle, seed=seed)
    if name == "cnn":
        from teleop.estimators.cnn import CnnEstimator

        return CnnEstimator(checkpoint, seed=seed, test_time_mirror=test_time_mirror)
    raise UnknownChoice("estimator", name, ESTIMATORS)
