"""The trained checkpoints that ship with silsim, each in its folder with its model card.

`robot/`: the default (the loop's `cnn` estimator, `silsim evaluate` without --model): trained
on the robot's own endoscope view, one region of interest per instrument tip.
`bench/`: the earlier model, trained on whole frames of the study's bench scene.
"""

from __future__ import annotations

from pathlib import Path

__all__ = [
    "BENCH_CHECKPOINT",
    "BENCH_MODEL_DIR",
    "MODELS_DIR",
    "MODEL_CARD",
    "ROBOT_CHECKPOINT",
    "ROBOT_MODEL_DIR",
    "SHIPPED_CHECKPOINT",
    "shipped_estimator",
]

MODELS_DIR = Path(__file__).parents[1] / "models"
BENCH_MODEL_DIR = MODELS_DIR / "bench"
BENCH_CHECKPOINT = BENCH_MODEL_DIR / "effnetv2b0_force_128.pt"
ROBOT_MODEL_DIR = MODELS_DIR / "robot"
ROBOT_CHECKPOINT = ROBOT_MODEL_DIR / "effnetv2b0_robot_roi64.pt"
SHIPPED_CHECKPOINT = ROBOT_CHECKPOINT
MODEL_CARD = SHIPPED_CHECKPOINT.parent / "MODEL_CARD.md"


def shipped_estimator(checkpoint: Path = SHIPPED_CHECKPOINT, **kwargs: object):
    """A ForceEstimator on a shipped checkpoint (kwargs go to ForceEstimator)."""
    from perception.runtime.estimator import ForceEstimator

    return ForceEstimator.from_checkpoint(checkpoint, **kwargs)
