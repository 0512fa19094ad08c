"""The runtime force estimator: frame -> preprocess -> backbone once -> head K times -> guardrails.

Backends: "onnx" (onnxruntime on the exported backbone; ~2x faster than eager torch here),
"onnx-int8" (the int8 backbone `silsim quantize` writes beside the checkpoint; 1.7-3.5x
faster again, forces within ~0.02 N: perception.runtime.quantize), "torch" (eager,
channels_last), "auto" (onnx-int8 when its file is there and was made from this very checkpoint,
else onnx, falling back to torch when onnxruntime or the export is unavailable; `fallback_reason`
says why). The head runs in one code path for all (perception.runtime.uncertainty.mc_head,
torch engine, masks drawn by numpy), so MC sampling is identical; the float backends agree
within 1e-4 N (tested).

Test-time mirror (a checkpoint's `test_time_mirror`, or the `test_time_mirror` argument when
the checkpoint carries a calibration for that reading): `embed` runs each crop and its
left-right mirror through the backbone in one batch and returns their mean embedding, so the
head, the calibrated uncertainty and the comparators all read that one embedding. Measured
on the robot view's validation sequences (shipped weights, int8): MAE 0.092 -> 0.084 N,
middle-level smoke 0.42 -> 0.37 N, glare 0.23 -> 0.19 N; the up-down mirror read the top of
the range 0.65 N low (the training augmentation mirrors left-right only), so it is not used.
Held out it meets the smoke target, but it doubles the backbone's crops and in the live loop
took the camera-to-haptic median past its target: the shipped checkpoint asks for it and also
carries the calibration without it, which the real-time session reads (docs/perception.md).

One estimate per instrument: `estimate_tips(frame, {side: TipView}, t)` cuts a region of
interest around each visible tip (perception.runtime.roi, at the size the checkpoint was
trained on) and runs all of them in one batch; a tip that is occluded or out of view gets an
Unknown estimate (NaN force and sigma, withheld), never a number.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
import threading
from collections.abc import Mapping, Sequence

import numpy as np

from perception.errors import CheckpointError, InvalidConfig, InvalidTimestamp, UnknownChoice
from perception.model.checkpoint import Checkpoint, load_checkpoint
from perception.runtime.calibrated import CalibratedUncertainty
from perception.runtime.guardrails import (
    ForceEstimate,
    GuardrailConfig,
    apply_guardrails,
    unknown_estimate,
)
from perception.runtime.preprocess import check_frame, preprocess_frame
from perception.runtime.quantize import (
    CHECKPOINT_SHA256_KEY,
    checkpoint_sha256,
    int8_onnx_path_for,
)
from perception.runtime.roi import RoiConfig, TipStatus, TipView, crop_roi, roi_side_px, tip_status
from perception.runtime.uncertainty import head_weights, mc_head

__all__ = ["BACKENDS", "ForceEstimator", "onnx_path_for", "unknown_estimate"]

BACKENDS = ("auto", "onnx", "onnx-int8", "torch")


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


def _uncertainty_for(checkpoint: Checkpoint, mirror: bool) -> dict:
    """The checkpoint's calibration for embeddings read with (or without) the mirror; an
    uncalibrated checkpoint reads either way (the raw MC spread)."""
    if not checkpoint.uncertainty or mirror == checkpoint.test_time_mirror:
        return checkpoint.uncertainty
    if not mirror and checkpoint.uncertainty_unmirrored:
        return checkpoint.uncertainty_unmirrored
    raise CheckpointError(
        checkpoint.path,
        f"its uncertainty is not calibrated {'with' if mirror else 'without'} the test-time "
        "mirror: `python -m perception.evaluation.calibrate --model CKPT --data DATA --out OUT "
        f"--test-time-mirror {'on' if mirror else 'off'}`",
    )


def _checked_time(t_exposure_s: object, source: str) -> float:
    """A time stamp as a float; InvalidTimestamp naming `source` for NaN/inf or a non-number."""
    try:
        t = float(t_exposure_s)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise InvalidTimestamp(source, t_exposure_s) from None
    if not math.isfinite(t):
        raise InvalidTimestamp(source, t_exposure_s)
    return t


def _checked_times(t_exposure_s: Sequence[float]) -> list[float]:
    """The time stamps as floats; InvalidTimestamp for the first NaN/inf or non-number."""
    return [_checked_time(t, f"frame {i}") for i, t in enumerate(t_exposure_s)]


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
        test_time_mirror: bool | None = None,
    ) -> None:
        import torch

        if backend not in BACKENDS:
            raise UnknownChoice("backend", backend, BACKENDS)
        if checkpoint.model.config.flow_channel:
            raise CheckpointError(
                checkpoint.path,
                "an OF-2 (flow-channel) model is a comparator, not a runtime estimator: score it "
                "with `silsim evaluate --comparators of2 --of2-model CKPT`",
            )
        self.checkpoint = checkpoint
        self.size_px = checkpoint.input_size_px
        self.mc_samples = checkpoint.mc_samples if mc_samples is None else int(mc_samples)
        if self.mc_samples < 0:
            raise InvalidConfig("mc_samples", mc_samples, ">= 0 (0 or 1: no sigma)")
        self.test_time_mirror = (
            checkpoint.test_time_mirror if test_time_mirror is None else bool(test_time_mirror)
        )
        uncertainty = _uncertainty_for(checkpoint, self.test_time_mirror)
        self.calibrated = (
            CalibratedUncertainty.from_payload(uncertainty, checkpoint.path)
            if uncertainty
            else None
        )
        # the head's dropout draws: none when the calibrated sigma gives them no weight (the
        # shipped fit weighs the Mahalanobis distance and the estimate only), same sigma
        self.mc_draws = (
            0 if self.calibrated is not None and not self.calibrated.reads_mc_sigma
            else self.mc_samples
        )  # fmt: skip
        if self.calibrated is not None:
            gate = self.calibrated.sigma_gate_n
        else:
            gate = checkpoint.sigma_p95_n if checkpoint.sigma_p95_n > 0 else math.inf
        self.guardrails = guardrails or GuardrailConfig(sigma_gate_n=gate)
        self.threads = threads or (os.cpu_count() or 1)
        self._thread_pools = threading.local()
        self._size_thread_pools()
        self.model = checkpoint.model.eval().to(memory_format=torch.channels_last)
        self.head = head_weights(self.model)
        self.rng = np.random.default_rng(seed)
        self.fallback_reason = ""
        self._onnx = None
        self.backend = "torch"
        if backend in ("auto", "onnx-int8"):
            self._onnx = self._open_int8(required=backend == "onnx-int8")
            self.backend = "torch" if self._onnx is None else "onnx-int8"
        if self._onnx is None and backend in ("auto", "onnx"):
            try:
                self._onnx, self.backend = self._open_onnx(), "onnx"
            except Exception as exc:
                if backend == "onnx":
                    raise
                self.fallback_reason = f"{type(exc).__name__}: {exc}"
        # torch for the head beside either backbone: numpy's OpenBLAS pool took 1.5 ms for
        # one 1280x1024 product on the loaded 2-core machine, torch on one thread 0.3 ms.
        self.head_engine = "torch"

    def _size_thread_pools(self) -> None:
        """Size torch's pools (OpenMP, MKL) to `threads` on the calling thread, once: their
        counts are per thread, so a thread that never set them (the loop's estimator thread,
        the real-time inference thread) ran the head's GEMM on every core (slower beside the
        physics, and rounded differently from the same call on the main thread)."""
        if not getattr(self._thread_pools, "sized", False):
            import torch

            torch.set_num_threads(self.threads)
            self._thread_pools.sized = True

    @classmethod
    def from_checkpoint(
        cls, path: str | os.PathLike, backend: str = "auto", **kwargs: object
    ) -> ForceEstimator:
        return cls(load_checkpoint(path), backend, **kwargs)

    def _open_int8(self, required: bool):
        """The int8 backbone's session, made from this very checkpoint (its SHA-256 is in
        the file: file times do not survive a git checkout); None when it is not there or
        not this checkpoint's and not `required`, else CheckpointError saying how to make it."""
        from perception.runtime.onnx_runtime import OnnxEmbedder

        path = int8_onnx_path_for(self.checkpoint.path)
        if not os.path.isfile(path):
            why = "does not exist"
        else:
            emb = OnnxEmbedder(path, self.threads)
            made_from = emb.metadata.get(CHECKPOINT_SHA256_KEY)
            if made_from == checkpoint_sha256(self.checkpoint.path):
                return emb
            why = "was made from another checkpoint"
        if not required:
            return None
        raise CheckpointError(
            path,
            f"int8 backbone {why}: run `silsim quantize --model {self.checkpoint.path} "
            "--data DATASET` (or use --backend onnx)",
        )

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
        """Preprocessed float32 (N, 3, S, S) -> embeddings (N, 1280); with the test-time
        mirror, the mean of each crop's and its left-right mirror's."""
        self._size_thread_pools()  # for the head after it too (raw)
        if not self.test_time_mirror:
            return self._backbone(batch)
        both = self._backbone(np.concatenate([batch, batch[..., ::-1]]))
        return 0.5 * (both[: len(batch)] + both[len(batch) :])

    def _backbone(self, batch: np.ndarray) -> np.ndarray:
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
        times = _checked_times(t_exposure_s)
        return self.guarded(self.prepare(frames), times)

    def prepare(self, frames: Sequence[np.ndarray], source: str = "frame") -> np.ndarray:
        """Frames (RGB uint8, any size) -> the network's input batch (N, 3, S, S)."""
        return np.stack(
            [
                preprocess_frame(f, self.size_px, source=f"{source} {i}")
                for i, f in enumerate(frames)
            ]
        )

    def guarded(self, batch: np.ndarray, t_exposure_s: Sequence[float]) -> list[ForceEstimate]:
        """A prepared batch and its (checked) times [s] -> guarded estimates: network,
        MC-dropout head, calibrated sigma, guardrails."""
        force, sigma = self.raw(batch)
        return [
            apply_guardrails(f, s, t, self.guardrails)
            for f, s, t in zip(force, sigma, t_exposure_s, strict=True)
        ]

    @property
    def roi(self) -> RoiConfig:
        """The ROI the checkpoint was trained on; a model trained on whole bench frames gets
        the bench views' framing (`BENCH_ROI_HALF_WIDTH_M`)."""
        half = self.checkpoint.roi_half_width_m
        return RoiConfig(half) if half > 0 else RoiConfig()

    def tip_crops(
        self, frame: np.ndarray, tips: Mapping[str, TipView]
    ) -> tuple[dict[str, np.ndarray], dict[str, TipStatus]]:
        """The network input of each estimable tip (its ROI crop at the input size) and every
        tip's status (perception.runtime.roi.tip_status)."""
        img = check_frame(frame, "frame")
        roi = self.roi
        status = {side: tip_status(tip, img.shape) for side, tip in tips.items()}
        crops = {
            side: crop_roi(img, tip.u_px, tip.v_px, roi_side_px(tip, roi), self.size_px)
            for side, tip in tips.items()
            if status[side] is TipStatus.OK
        }
        return crops, status

    def estimate_tips(
        self, frame: np.ndarray, tips: Mapping[str, TipView], t_exposure_s: float
    ) -> dict[str, ForceEstimate]:
        """One guarded estimate per instrument from one frame (RGB (H, W, 3)).

        `tips` maps a side ("left", "right") to its `TipView` (projected pixel [px],
        visibility); `t_exposure_s` is the frame's mid-exposure time [s]. The visible tips'
        crops go through the network in one batch. A tip that is not visible, out of the
        frame or without a finite position gives `unknown_estimate` (withheld, NaN). A NaN/inf
        time stamp raises InvalidTimestamp.
        """
        # checked even when every tip is Unknown: the haptic side orders by the stamp
        t = _checked_time(t_exposure_s, "frame")
        crops, _ = self.tip_crops(frame, tips)
        out = {side: unknown_estimate(t) for side in tips}
        if crops:
            sides = list(crops)
            got = self.estimate_batch([crops[s] for s in sides], [t] * len(sides))
            out.update(zip(sides, got, strict=True))
        return out

    def raw(self, batch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Preprocessed batch -> unguarded (force (N,) [N], sigma (N,) [N]): the calibrated
        sigma when the checkpoint carries one (perception.runtime.calibrated), else the raw
        MC-dropout spread."""
        emb = self.embed(batch)
        res = mc_head(emb, self.head, self.mc_draws, self.rng, self.head_engine)
        if self.calibrated is None:
            return res.force_n, res.sigma_n
        return res.force_n, self.calibrated.sigma_n(emb, res.sigma_n, res.force_n)

    @property
    def interval_z(self) -> float:
        """z of the +- z sigma interval at the calibrated level (1.645 = 90 % uncalibrated)."""
        return self.calibrated.z if self.calibrated is not None else 1.6448536269514722
