"""The training state file that lets `silsim train --resume` continue a run where it stopped.

Written atomically after every epoch beside the checkpoint (`CKPT.state.pt`): the model,
optimizer and LR-scheduler states, the epoch reached, the history, the early-stopping count,
the best weights so far, and every random stream the next epoch draws from (torch's global
generator for dropout and stochastic depth, the shuffling generator of the training loader,
the augmentation generator). Restoring them makes a resumed run take the same steps as one
that never stopped: on one thread, 1 + 1 epochs give the 2-epoch run's weights bit for bit
(tested). The state is loaded with `weights_only=True`, so no code runs.
"""

from __future__ import annotations

import os
from dataclasses import asdict
from typing import Any

import torch

from perception.errors import CheckpointError, ResumeMismatch

__all__ = ["RESUMABLE_FIELDS", "STATE_FORMAT", "load_train_state", "save_train_state", "state_path"]

STATE_FORMAT = "silsim-train-state/1"
RESUMABLE_FIELDS = ("epochs", "max_train_s", "threads", "precise_bn_batches")
"""TrainConfig fields a resumed run may change (more epochs, a new budget, other threads, the
BatchNorm statistics validation uses): none changes a gradient step. With precise BN on,
a resumed run re-validates the saved best weights, so that later epochs compete with it on
equal terms."""


def state_path(checkpoint_path: str | os.PathLike) -> str:
    """Where the training state of a checkpoint lives: `CKPT.state.pt` beside it."""
    return os.path.splitext(os.fspath(checkpoint_path))[0] + ".state.pt"


def save_train_state(path: str, state: dict[str, Any]) -> None:
    """Write the state dict atomically (a crash mid-write keeps the previous epoch's state)."""
    payload = {"format": STATE_FORMAT, **state}
    tmp = path + ".tmp"
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    torch.save(payload, tmp)
    os.replace(tmp, path)


def load_train_state(path: str, config) -> dict[str, Any]:
    """The saved state, after checking it was made by the same configuration.

    `config` (a TrainConfig) may differ from the saved one only in `RESUMABLE_FIELDS`; any
    other difference raises ResumeMismatch naming the fields.
    """
    if not os.path.isfile(path):
        raise CheckpointError(path, "no training state to resume (train once without --resume)")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise CheckpointError(path, f"not a readable training state ({exc})") from exc
    if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
        raise CheckpointError(path, f"not a training state of format {STATE_FORMAT!r}")
    # a field added since the state was saved reads as its default: what the code did then
    saved = {**asdict(type(config)()), **dict(state.get("config", {}))}
    now = asdict(config)
    differ = sorted(
        k for k in set(saved) | set(now) if k not in RESUMABLE_FIELDS and saved.get(k) != now.get(k)
    )
    if differ:
        raise ResumeMismatch(path, {k: (saved.get(k), now.get(k)) for k in differ})
    return state
