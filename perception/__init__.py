"""Image-only force estimation: dataset, EfficientNetV2-B0 regressor, uncertainty, guardrails.

Exports are resolved lazily (PEP 562), so `import perception` imports neither torch nor cv2;
`perception.ForceEstimator` imports what it needs on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

# robot's import sets the headless MUJOCO_GL default; it runs before any perception module
# imports mujoco (perception.data.projection does), and mujoco reads it once, when imported
import robot  # noqa: F401
from perception.errors import ConfigError, PerceptionError

_LAZY = {
    "Band": "perception.runtime.guardrails",
    "ForceEstimate": "perception.runtime.guardrails",
    "GuardrailConfig": "perception.runtime.guardrails",
    "apply_guardrails": "perception.runtime.guardrails",
    "band_of": "perception.runtime.guardrails",
    "DatasetWriter": "perception.data.dataset",
    "ForceDataset": "perception.data.dataset",
    "FrameRecord": "perception.data.dataset",
    "load_dataset": "perception.data.dataset",
    "Split": "perception.data.splits",
    "make_split": "perception.data.splits",
    "ForceEstimator": "perception.runtime.estimator",
    "ForceRegressor": "perception.model.network",
    "load_checkpoint": "perception.model.checkpoint",
    "TrainConfig": "perception.training.train",
    "train": "perception.training.train",
    "preprocess_frame": "perception.runtime.preprocess",
    "PERTURBATIONS": "perception.data.perturb",
    "perturb": "perception.data.perturb",
}

__all__ = ["ConfigError", "PerceptionError", *_LAZY]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'perception' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
