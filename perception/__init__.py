"""Image-only force estimation: dataset, EfficientNetV2-B0 regressor, uncertainty, guardrails."""

from perception.errors import PerceptionError

__all__ = ["PerceptionError"]
