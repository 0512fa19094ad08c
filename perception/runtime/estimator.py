"""The runtime force estimator: frame -> preprocess -> backbone once -> head K times -> guardrails.

Backends: "onnx" (onnxruntime on the exported backbone; ~2x faster than eager torch here),
"torch" (eager, channels_last), "auto" (onnx, falling back to torch when onnxruntime or the
export is unavailable; `fallback_reason` says why). The head runs in one code path for both
(perception.runtime.uncertainty.mc_head, torch engine, masks drawn by numpy), so MC sampling is
identical; backends agree within 1e-4 N (tested).
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from collections.abc import Sequence

import numpy as np

from perception.errors import InvalidConfig, InvalidTimestamp, UnknownChoice
from perception.model.checkpoint import Checkpoint, load_checkpoint
from perception.runtime.guardrails import ForceEstimate, GuardrailConfig, apply_guardrails
from perception.runtime.preprocess import preprocess_frame
from perception.runtime.uncertainty import head_weights, mc_head

__all__ = ["BACKENDS", "ForceEstimator", "onnx_path_for"]

BACKENDS = ("auto", "onnx", "torch")


def onnx_path_for(checkpoint_path: str) -> str:
    """Where the exported backbone of a checkpoint lives: beside it, else in the temp dir."""
    beside = os.path.splitext(checkpoint_path)[0] + ".onnx"
    folder = os.path.dirname(os.path.abspath(beside))
    if os.access(folder, os.W_OK) or os.path.isfile(beside):
        return beside
    # hashlib, not hash(): str hashes change per process, so the export would never be reused
    digest = hashlib.sha1(os.path.abspath(checkpoint_path).encode()).hexdigest()[:16]
    name = f"silsim_{digest}.onnx"
    return os.path.join(tempfile.gettempdir(), name)


class ForceEstimator:
    """Guarded force estimates with MC-dropout sigma from one checkpoint.

    `threads` (torch and onnxruntime intra-op; 0 = every core) defaults to 1: the estimator
    shares two cores with physics and rendering, and a 2-thread torch pool on an
    oversubscribed 2-core machine took ~1 s per 128 px prediction instead of ~25 ms (barrier
    waits). Note torch's thread count is process-wide (`torch.set_num_threads`).
    """

    def __init__(
        self,
        checkpoint: Checkpoint,
        backend: str = "auto",
        mc_samples: int | None = None,
        seed: int = 0,
        threads: int = 1,
        guardrails: GuardrailConfig | None = None,
    ) -> None:
        import torch

        if backend not in BACKENDS:
            raise UnknownChoice("backend", backend, BACKENDS)
        self.checkpoint = checkpoint
        self.size_px = checkpoint.input_size_px
        self.mc_samples = checkpoint.mc_samples if mc_samples is None else int(mc_samples)
        if self.mc_samples < 0:
            raise InvalidConfig("mc_samples", mc_samples, ">= 0 (0 or 1: no sigma)")
        gate = checkpoint.sigma_p95_n if checkpoint.sigma_p95_n > 0 else math.inf
        self.guardrails = guardrails or GuardrailConfig(sigma_gate_n=gate)
        self.threads = threads or (os.cpu_count() or 1)
        torch.set_num_threads(self.threads)
        self.model = checkpoint.model.eval().to(memory_format=torch.channels_last)
        self.head = head_weights(self.model)
        self.rng = np.random.default_rng(seed)
        self.fallback_reason = ""
        self._onnx = None
        if backend in ("auto", "onnx"):
            try:
                self._onnx = self._open_onnx()
            except Exception as exc:
                if backend == "onnx":
                    raise
                self.fallback_reason = f"{type(exc).__name__}: {exc}"
        self.backend = "onnx" if self._onnx is not None else "torch"
        # torch for the head beside either backbone: numpy's OpenBLAS pool took 1.5 ms for
        # one 1280x1024 product on the loaded 2-core machine, torch on one thread 0.3 ms.
        self.head_engine = "torch"

    @classmethod
    def from_checkpoint(
        cls, path: str | os.PathLike, backend: str = "auto", **kwargs: object
    ) -> ForceEstimator:
        return cls(load_checkpoint(path), backend, **kwargs)

    def _open_onnx(self):
        from perception.runtime.onnx_runtime import OnnxEmbedder, export_backbone_onnx

        ck = self.checkpoint.path
        path = onnx_path_for(ck)
        stale = not os.path.isfile(path) or os.path.getmtime(path) < os.path.getmtime(ck)
        if stale:
            export_backbone_onnx(self.model, path, self.size_px)
        emb = OnnxEmbedder(path, self.threads)
        if emb.input_size_px not in (None, self.size_px):  # a stale file of another size
            export_backbone_onnx(self.model, path, self.size_px)
            emb = OnnxEmbedder(path, self.threads)
        return emb

    def embed(self, batch: np.ndarray) -> np.ndarray:
        """Preprocessed float32 (N, 3, S, S) -> embeddings (N, 1280)."""
        if self._onnx is not None:
            return self._onnx(batch)
        import torch

        with torch.inference_mode():
            x = torch.from_numpy(np.ascontiguousarray(batch, np.float32))
            return self.model.embed(x.contiguous(memory_format=torch.channels_last)).numpy()

    def estimate(self, frame: np.ndarray, t_exposure_s: float) -> ForceEstimate:
        """One frame (RGB uint8, or float in [0, 1], (H, W, 3)) and its mid-exposure time [s]
        -> guarded estimate stamped with that time.

        The time stamp is required: the haptic side orders estimates by it (an estimate not
        later than the last one is stale and ignored) and latency = issue - exposure. Pass the
        rendered frame's `t_exposure_s`; a NaN/inf one raises InvalidTimestamp.
        """
        return self.estimate_batch([frame], [t_exposure_s])[0]

    def estimate_batch(
        self, frames: Sequence[np.ndarray], t_exposure_s: Sequence[float]
    ) -> list[ForceEstimate]:
        """Frames and their mid-exposure times [s] -> guarded estimates; every frame and time
        stamp is checked before any is estimated (InvalidTimestamp for a NaN/inf time)."""
        if len(frames) != len(t_exposure_s):
            raise InvalidConfig("t_exposure_s", len(t_exposure_s), f"{len(frames)} times")
        if not frames:
            return []
        times = []
        for i, t in enumerate(t_exposure_s):
            try:
                ok = math.isfinite(float(t))
            except (TypeError, ValueError, OverflowError):
                ok = False
            if not ok:
                raise InvalidTimestamp(f"frame {i}", t)
            times.append(float(t))
        batch = np.stack(
            [preprocess_frame(f, self.size_px, source=f"frame {i}") for i, f in enumerate(frames)]
        )
        res = mc_head(self.embed(batch), self.head, self.mc_samples, self.rng, self.head_engine)
        return [
            apply_guardrails(f, s, t, self.guardrails)
            for f, s, t in zip(res.force_n, res.sigma_n, times, strict=True)
        ]

    def raw(self, batch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Preprocessed batch -> unguarded (force (N,) [N], sigma (N,) [N]) (evaluation)."""
        res = mc_head(self.embed(batch), self.head, self.mc_samples, self.rng, self.head_engine)
        return res.force_n, res.sigma_n
