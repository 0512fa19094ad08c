"""The trained checkpoint that ships with silsim (see perception/models/MODEL_CARD.md)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["MODELS_DIR", "MODEL_CARD", "SHIPPED_CHECKPOINT", "shipped_estimator"]

MODELS_DIR = Path(__file__).parents[1] / "models"
SHIPPED_CHECKPOINT = MODELS_DIR / "effnetv2b0_force_128.pt"
MODEL_CARD = MODELS_DIR / "MODEL_CARD.md"


def shipped_estimator(**kwargs: object):
    """A ForceEstimator on the shipped checkpoint (kwargs go to ForceEstimator)."""
    from perception.runtime.estimator import ForceEstimator

    return ForceEstimator.from_checkpoint(SHIPPED_CHECKPOINT, **kwargs)
