"""Checkpoint file of the force regressor: weights + everything inference and the gate need.

A checkpoint is a `torch.save`d dict (loaded with `weights_only=True`, so no code runs):
format id, architecture id, input size [px], input normalisation, network config, weights
(fp16 for shipping, or fp32), the validation sigma 95th percentile [N] (the uncertainty gate),
MC-dropout sample count, training metadata and metrics; optionally the ROI a tip-centred
model was trained on (`roi_half_width_m`, perception.runtime.roi; absent: full frames) and
the calibrated uncertainty (`uncertainty`, perception.runtime.calibrated) and whether the
estimator averages each crop with its mirror (`test_time_mirror`; then, optionally, the
calibration for reading without it, `uncertainty_unmirrored`). Loading one of
another format, architecture or input size raises CheckpointMismatch.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any

import torch

from perception.errors import CheckpointError, CheckpointMismatch, InvalidConfig, PerceptionError
from perception.model.network import (
    ARCHITECTURE_ID,
    IMAGENET_MEAN,
    IMAGENET_STD,
    ForceRegressor,
    NetworkConfig,
)

__all__ = [
    "CHECKPOINT_FORMAT",
    "Checkpoint",
    "check_checkpoint_path",
    "load_checkpoint",
    "save_checkpoint",
]

CHECKPOINT_FORMAT = "silsim-force-checkpoint/1"
NORMALISATION = {
    "input": "RGB float NCHW in [0, 1] (uint8 / 255)",
    "inside_model": "ImageNet mean/std",
    "mean": list(IMAGENET_MEAN),
    "std": list(IMAGENET_STD),
}
NORMALISATIONS = {  # by NetworkConfig.input_norm
    "imagenet": NORMALISATION,
    "per_crop": {
        "input": NORMALISATION["input"],
        "inside_model": "per crop: minus its per-channel mean, over its overall standard deviation",
    },
}


@dataclass(frozen=True)
class Checkpoint:
    """A loaded checkpoint: the model (eval mode, fp32) and its metadata."""

    path: str
    model: ForceRegressor
    input_size_px: int
    sigma_p95_n: float
    mc_samples: int
    training: dict[str, Any] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)
    roi_half_width_m: float = 0.0
    """Half width [m] of the tip-centred ROI the model was trained on (0: full frames)."""
    uncertainty: dict[str, Any] = field(default_factory=dict)
    """Calibrated uncertainty parameters (empty: the raw MC-dropout sigma and p95 gate)."""
    test_time_mirror: bool = False
    """Embed each crop and its left-right mirror and read force from their mean embedding
    (test-time augmentation; the estimator, and the calibration fitted on it)."""
    uncertainty_unmirrored: dict[str, Any] = field(default_factory=dict)
    """On a mirrored checkpoint, the calibration fitted without the mirror (for a caller that
    cannot afford it, e.g. the live loop); empty if there is none."""


def save_checkpoint(
    path: str | os.PathLike,
    model: ForceRegressor,
    input_size_px: int,
    sigma_p95_n: float,
    mc_samples: int,
    training: dict[str, Any] | None = None,
    metrics: dict[str, Any] | None = None,
    fp16: bool = False,
    roi_half_width_m: float = 0.0,
    uncertainty: dict[str, Any] | None = None,
    test_time_mirror: bool = False,
) -> None:
    """Write a checkpoint (atomically: a crash never leaves half a file)."""
    state = {
        k: (v.half() if fp16 and v.is_floating_point() else v.clone())
        for k, v in model.state_dict().items()
    }
    payload = {
        "format": CHECKPOINT_FORMAT,
        "architecture": ARCHITECTURE_ID,
        "input_size_px": int(input_size_px),
        "normalisation": NORMALISATIONS[model.config.input_norm],
        "network": {
            "drop_connect_rate": model.config.drop_connect_rate,
            "head_dropout_p": model.config.head_dropout_p,
            "input_norm": model.config.input_norm,
            "flow_channel": model.config.flow_channel,
        },
        "weights_dtype": "float16" if fp16 else "float32",
        "state_dict": state,
        "sigma_p95_n": float(sigma_p95_n),
        "mc_samples": int(mc_samples),
        "training": _plain(training or {}),
        "metrics": _plain(metrics or {}),
        "roi_half_width_m": float(roi_half_width_m),
        "uncertainty": uncertainty or {},
        "test_time_mirror": bool(test_time_mirror),
    }
    path = os.fspath(path)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + ".tmp"
    torch.save(payload, tmp)
    os.replace(tmp, path)


def check_checkpoint_path(path: str | os.PathLike) -> None:
    """InvalidConfig, before any work, when a checkpoint (and the files written beside it)
    could not be written at `path`: a folder there, or a folder that cannot hold a file."""
    import tempfile

    path = os.fspath(path)
    if os.path.isdir(path):
        raise InvalidConfig("--out", path, "a checkpoint file path (e.g. model.pt), not a folder")
    folder = os.path.dirname(os.path.abspath(path))
    try:
        os.makedirs(folder, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise InvalidConfig("--out", path, f"a path in a writable folder ({exc})") from exc


def _plain(obj: dict[str, Any]) -> dict[str, Any]:
    """JSON-plain copy (numpy scalars -> numbers, anything else -> str): loadable weights-only."""

    def default(o: object) -> object:
        item = getattr(o, "item", None)
        return item() if callable(item) else str(o)

    return json.loads(json.dumps(obj, default=default))


def load_checkpoint(
    path: str | os.PathLike, expected_input_size_px: int | None = None
) -> Checkpoint:
    """Load and check a checkpoint; CheckpointMismatch for another architecture/size/format."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise CheckpointError(path, "file does not exist")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise CheckpointError(path, f"not a readable torch checkpoint ({exc})") from exc
    if not isinstance(payload, dict) or "format" not in payload:
        raise CheckpointMismatch(path, "format", None, CHECKPOINT_FORMAT)
    if payload["format"] != CHECKPOINT_FORMAT:
        raise CheckpointMismatch(path, "format", payload["format"], CHECKPOINT_FORMAT)
    if payload.get("architecture") != ARCHITECTURE_ID:
        raise CheckpointMismatch(path, "architecture", payload.get("architecture"), ARCHITECTURE_ID)
    size = payload.get("input_size_px")
    if expected_input_size_px is not None and size != expected_input_size_px:
        raise CheckpointMismatch(path, "input_size_px", size, expected_input_size_px)
    try:  # a hand-edited or foreign payload: one clear error, not a KeyError/TypeError
        size_px = int(size)
        sigma_p95_n = float(payload["sigma_p95_n"])
        mc_samples = int(payload["mc_samples"])
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(
            path,
            "missing or malformed input_size_px / sigma_p95_n / "
            f"mc_samples ({type(exc).__name__}: {exc})",
        ) from exc
    net = payload.get("network", {})
    try:
        model = ForceRegressor(NetworkConfig(**net))
    except (TypeError, PerceptionError) as exc:
        raise CheckpointMismatch(
            path,
            "network",
            net,
            "NetworkConfig fields drop_connect_rate, head_dropout_p, input_norm, flow_channel",
        ) from exc
    own = model.state_dict()
    state = payload.get("state_dict", {})
    if not isinstance(state, dict):
        state = {}

    def differs(k: str) -> bool:  # a non-tensor entry differs too (no AttributeError)
        return not isinstance(state[k], torch.Tensor) or state[k].shape != own[k].shape

    if set(state) != set(own) or any(differs(k) for k in own):
        bad = sorted(set(state) ^ set(own))[:5] or [k for k in own if differs(k)][:5]
        raise CheckpointMismatch(
            path,
            "weights",
            f"keys/shapes differing at {bad}",
            "the state dict of " + ARCHITECTURE_ID,
        )
    model.load_state_dict({k: v.to(own[k].dtype) for k, v in state.items()})
    model.eval()
    mirror = payload.get("test_time_mirror", False)
    if not isinstance(mirror, bool):
        raise CheckpointMismatch(path, "test_time_mirror", mirror, "true or false")
    return Checkpoint(
        path=path,
        model=model,
        input_size_px=size_px,
        sigma_p95_n=sigma_p95_n,
        mc_samples=mc_samples,
        training=dict(payload.get("training", {})),
        metrics=dict(payload.get("metrics", {})),
        roi_half_width_m=float(payload.get("roi_half_width_m", 0.0)),
        uncertainty=dict(payload.get("uncertainty") or {}),
        test_time_mirror=mirror,
        uncertainty_unmirrored=dict(payload.get("uncertainty_unmirrored") or {}),
    )
