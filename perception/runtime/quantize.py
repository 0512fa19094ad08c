"""`silsim quantize`: the int8 backbone of a checkpoint (onnxruntime static quantisation).

Weights int8 per output channel, activations uint8 (QDQ format), their ranges calibrated on
unaugmented crops of the checkpoint's own training part (MinMax over `crops` of them, seeded).
Why: at 6 Hz every network call in the live loop starts cold and re-reads the backbone's
weights from memory (22 MB in float32, 6 MB in int8), and the int8 kernels (VNNI) are faster:
measured on this project's 2-core VM, a two-tip call took 8.5 -> 5.0 ms after a 160 ms sleep
and 7.4 -> 2.1 ms back to back, while the held-out force MAE moved 0.105 -> 0.102 N (3000
test crops; forces differ by 0.013 N on average, 0.17 N at most). The estimator's `auto`
backend uses the file when it is there and was made from that very checkpoint (its SHA-256
is in the file's metadata).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import os
import sys
import tempfile

import numpy as np

from perception.errors import CheckpointError, InvalidConfig, check_seed

__all__ = [
    "CHECKPOINT_SHA256_KEY",
    "add_arguments",
    "checkpoint_sha256",
    "int8_onnx_path_for",
    "main",
    "quantize_backbone",
]

CHECKPOINT_SHA256_KEY = "silsim_checkpoint_sha256"
"""The int8 file's metadata entry naming the checkpoint it was made from."""


def checkpoint_sha256(checkpoint_path: str | os.PathLike) -> str:
    with open(checkpoint_path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def int8_onnx_path_for(checkpoint_path: str | os.PathLike) -> str:
    """Where a checkpoint's int8 backbone lives: beside it, `NAME.int8.onnx`."""
    return os.path.splitext(os.fspath(checkpoint_path))[0] + ".int8.onnx"


def _calibration_crops(checkpoint, data_root: str, crops: int, seed: int) -> np.ndarray:
    """(crops, 3, S, S) float32: seeded unaugmented crops of the checkpoint's training part."""
    from perception.data.dataset import load_dataset
    from perception.data.splits import make_split
    from perception.data.torch_data import FrameTensorDataset, select_estimable

    cfg = checkpoint.training.get("config", {})
    dataset = load_dataset(data_root)
    train = list(
        make_split(dataset.records, cfg.get("split", "sequence"), cfg.get("seed", 0)).train
    )
    roi = checkpoint.roi_half_width_m
    if roi:
        train = select_estimable(dataset, train)
    if len(train) < crops:
        raise InvalidConfig(
            "crops", crops, f"at most the {len(train)} training frames of {data_root}"
        )
    pick = np.random.default_rng(seed).permutation(len(train))[:crops]
    ds = FrameTensorDataset(
        dataset, [train[k] for k in pick], checkpoint.input_size_px, roi_half_width_m=roi
    )
    return np.stack([ds[k][0].numpy() for k in range(len(ds))])


def quantize_backbone(
    checkpoint_path: str | os.PathLike, data_root: str, crops: int = 256, seed: int = 0
) -> str:
    """Write the int8 backbone of a checkpoint beside it (atomic) and return its path."""
    import onnx
    from onnxruntime.quantization import (
        CalibrationDataReader,
        CalibrationMethod,
        QuantFormat,
        QuantType,
        quantize_static,
    )

    from perception.model.checkpoint import load_checkpoint
    from perception.runtime.onnx_runtime import export_backbone_onnx

    if crops < 1:
        raise InvalidConfig("crops", crops, "an integer >= 1")
    check_seed(seed)
    ck = load_checkpoint(checkpoint_path)
    x = _calibration_crops(ck, data_root, crops, seed)

    class Crops(CalibrationDataReader):
        def __init__(self) -> None:
            self.batches = iter(np.array_split(x, max(1, len(x) // 16)))

        def get_next(self) -> dict[str, np.ndarray] | None:
            batch = next(self.batches, None)
            return None if batch is None else {"image": batch}

    out = int8_onnx_path_for(checkpoint_path)
    tmp = out + ".tmp"
    root = logging.getLogger()
    level = root.level
    root.setLevel(logging.ERROR)  # quantize_static's "consider pre-processing" advice
    # the float backbone exported from this checkpoint now, never a file beside it that
    # may be another's (the estimator judges those by file times)
    with tempfile.TemporaryDirectory() as folder:
        fp32 = export_backbone_onnx(ck.model, os.path.join(folder, "fp32.onnx"), ck.input_size_px)
        try:
            quantize_static(
                fp32,
                tmp,
                Crops(),
                quant_format=QuantFormat.QDQ,
                per_channel=True,
                activation_type=QuantType.QUInt8,
                weight_type=QuantType.QInt8,
                calibrate_method=CalibrationMethod.MinMax,
            )
        finally:
            root.setLevel(level)
    model = onnx.load(tmp)
    onnx.helper.set_model_props(model, {CHECKPOINT_SHA256_KEY: checkpoint_sha256(checkpoint_path)})
    onnx.save(model, tmp)
    os.replace(tmp, out)
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", required=True, help="checkpoint (.pt) to quantise")
    parser.add_argument("--data", required=True, help="the dataset it was trained on")
    parser.add_argument(
        "--crops", type=int, default=256, help="training crops that set the ranges (default 256)"
    )
    parser.add_argument("--seed", type=int, default=0)


def main(args: argparse.Namespace) -> int:
    if not os.path.isfile(args.model):
        raise CheckpointError(args.model, "file does not exist")
    path = quantize_backbone(args.model, args.data, args.crops, args.seed)
    print(json.dumps({"int8_onnx": path, "bytes": os.path.getsize(path)}), file=sys.stdout)
    return 0
