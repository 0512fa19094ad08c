"""ONNX export of the backbone (image -> embedding) and its onnxruntime session.

Only the backbone + GAP is exported: the head runs in perception.runtime.uncertainty for both
backends, so MC-dropout sampling is identical and torch and ONNX differ only by the backbone's
float rounding. The batch axis is dynamic; the input size is fixed at export.
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from perception.errors import CheckpointError

__all__ = ["OnnxEmbedder", "export_backbone_onnx"]


def export_backbone_onnx(model, path: str | os.PathLike, size_px: int, opset: int = 17) -> str:
    """Export `model.embed` (N, 3, S, S) [0, 1] -> (N, 1280) to `path` (atomic write)."""
    import torch

    class _Embed(torch.nn.Module):
        def __init__(self, m) -> None:
            super().__init__()
            self.m = m

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            return self.m.embed(x)

    path = os.fspath(path)
    tmp = path + ".tmp"
    was_training = model.training
    model.eval()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)  # TorchScript exporter notice
            torch.onnx.export(
                _Embed(model),
                (torch.zeros(1, 3, size_px, size_px),),
                tmp,
                dynamo=False,
                input_names=["image"],
                output_names=["embedding"],
                opset_version=opset,
                dynamic_axes={"image": {0: "batch"}, "embedding": {0: "batch"}},
            )
    finally:
        model.train(was_training)
    os.replace(tmp, path)
    return path


class OnnxEmbedder:
    """onnxruntime session of an exported backbone: float32 (N, 3, S, S) -> (N, 1280)."""

    def __init__(self, path: str | os.PathLike, threads: int = 0) -> None:
        import onnxruntime as ort

        self.path = os.fspath(path)
        if not os.path.isfile(self.path):
            raise CheckpointError(self.path, "ONNX file does not exist")
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads or (os.cpu_count() or 1)
        opts.inter_op_num_threads = 1
        opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        # No busy-waiting between runs: the loop shares 2 cores with physics and rendering.
        opts.add_session_config_entry("session.intra_op.allow_spinning", "0")
        self.session = ort.InferenceSession(self.path, opts, providers=["CPUExecutionProvider"])
        self.metadata: dict[str, str] = dict(self.session.get_modelmeta().custom_metadata_map)
        shape = self.session.get_inputs()[0].shape
        self.input_size_px = int(shape[2]) if isinstance(shape[2], int) else None

    def __call__(self, batch: np.ndarray) -> np.ndarray:
        x = np.ascontiguousarray(batch, dtype=np.float32)
        return self.session.run(["embedding"], {"image": x})[0]
