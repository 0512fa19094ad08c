"""Image-only force estimation: dataset, EfficientNetV2-B0 regressor, uncertainty, guardrails.

Exports are resolved lazily (PEP 562), so `import perception` imports neither torch nor cv2;
`perception.ForceEstimator` imports what it needs on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

from perception.errors import PerceptionError

_LAZY = {
    "Band": "perception.guardrails",
    "ForceEstimate": "perception.guardrails",
    "GuardrailConfig": "perception.guardrails",
    "apply_guardrails": "perception.guardrails",
    "band_of": "perception.guardrails",
    "DatasetWriter": "perception.dataset",
    "ForceDataset": "perception.dataset",
    "FrameRecord": "perception.dataset",
    "load_dataset": "perception.dataset",
    "Split": "perception.splits",
    "make_split": "perception.splits",
    "ForceEstimator": "perception.estimator",
    "ForceRegressor": "perception.network",
    "load_checkpoint": "perception.checkpoint",
    "TrainConfig": "perception.train",
    "train": "perception.train",
    "preprocess_frame": "perception.preprocess",
    "PERTURBATIONS": "perception.perturb",
    "perturb": "perception.perturb",
}

__all__ = ["PerceptionError", *_LAZY]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'perception' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
