"""`silsim bench perception`: per-prediction latency (batch 1) at the shipped size and at 384 px.

One prediction = preprocess (check, resize a camera frame, scale) + network (backbone) +
MC-dropout head (K samples, the estimator's engine) + guardrails, for eager torch
(channels_last), onnxruntime and its int8 backbone (silsim quantize). Median and 95th
percentile over `--repeats` calls after a warm-up; the split per stage and the cost of the K
head samples (vs the single dropout-free head) are given too.
Without --model the weights are random (latency does not depend on their values).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from typing import NamedTuple

import numpy as np

__all__ = ["BenchRow", "add_arguments", "bench", "main"]


class BenchRow(NamedTuple):
    """Latency figures of one (input size, backend) [ms]."""

    size_px: int
    backend: str
    threads: int
    median_ms: float
    p95_ms: float
    preprocess_ms: float
    network_ms: float
    head_mc_ms: float
    head_single_ms: float
    guardrails_ms: float
    mc_samples: int
    """The head's dropout draws per prediction (0 when the calibrated sigma gives them no
    weight: perception.runtime.estimator)."""
    two_tips_median_ms: float = float("nan")
    """`estimate_tips` for both instruments (ROI crops in one batch, through guardrails)."""
    two_tips_p95_ms: float = float("nan")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from perception.runtime.shipped import SHIPPED_CHECKPOINT

    shipped = str(SHIPPED_CHECKPOINT) if SHIPPED_CHECKPOINT.is_file() else None
    parser.add_argument(
        "--model",
        default=shipped,
        help="checkpoint to time at its size "
        "(default: the shipped model); other sizes use random weights",
    )
    parser.add_argument("--sizes", default="128,384", help="input sizes [px], comma separated")
    parser.add_argument(
        "--backends",
        default="torch,onnx",
        help="torch, onnx and/or onnx-int8 (the last at the model's size only; silsim quantize)",
    )
    parser.add_argument("--repeats", type=int, default=50, help="timed calls per case")
    parser.add_argument("--frame-px", type=int, default=384, help="camera frame size [px]")
    parser.add_argument(
        "--threads",
        default="1",
        help="thread counts to time, comma separated (0: every core; default 1, the estimator's)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _ms(samples: list[float]) -> tuple[float, float]:
    a = np.asarray(samples) * 1e3
    return float(np.median(a)), float(np.percentile(a, 95))


def _checkpoint_for(size: int, model_path: str | None, tmp: str) -> str:
    from perception.model.checkpoint import load_checkpoint, save_checkpoint
    from perception.model.network import ForceRegressor

    if model_path and load_checkpoint(model_path).input_size_px == size:
        return model_path
    path = os.path.join(tmp, f"random_{size}.pt")
    save_checkpoint(path, ForceRegressor().eval(), size, 1.0, 8)
    return path


def bench(
    sizes: list[int],
    backends: list[str],
    repeats: int,
    frame_px: int,
    model_path: str | None = None,
    threads: tuple[int, ...] = (1,),
) -> list[BenchRow]:
    from perception.runtime.estimator import ForceEstimator
    from perception.runtime.guardrails import apply_guardrails
    from perception.runtime.preprocess import preprocess_frame
    from perception.runtime.roi import TipView
    from perception.runtime.uncertainty import mc_head

    rng = np.random.default_rng(0)
    frame = rng.integers(0, 256, (frame_px, frame_px, 3), dtype=np.uint8)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for size in sizes:
            ck = _checkpoint_for(size, model_path, tmp)
            for backend, n_threads in ((b, n) for b in backends for n in threads):
                if backend == "onnx-int8" and ck != model_path:
                    continue  # random weights have no int8 backbone (silsim quantize)
                est = ForceEstimator.from_checkpoint(ck, backend=backend, threads=n_threads)
                for _ in range(5):
                    est.estimate(frame, 0.0)
                total, pre, net, head, single, guard = [], [], [], [], [], []
                for _ in range(repeats):
                    t0 = time.perf_counter()
                    x = preprocess_frame(frame, est.size_px)[None]
                    t1 = time.perf_counter()
                    emb = est.embed(x)
                    t2 = time.perf_counter()
                    res = mc_head(emb, est.head, est.mc_draws, est.rng, est.head_engine)
                    t3 = time.perf_counter()
                    apply_guardrails(res.force_n[0], res.sigma_n[0], 0.0, est.guardrails)
                    t4 = time.perf_counter()
                    mc_head(emb, est.head, 0, est.rng, est.head_engine)
                    t5 = time.perf_counter()
                    total.append(t4 - t0)
                    pre.append(t1 - t0)
                    net.append(t2 - t1)
                    head.append(t3 - t2)
                    guard.append(t4 - t3)
                    single.append(t5 - t4)
                scale = frame_px / 2 / (2 * est.roi.half_width_m)  # each ROI: half the frame
                tips = {
                    "left": TipView(frame_px * 0.3, frame_px * 0.5, True, scale),
                    "right": TipView(frame_px * 0.7, frame_px * 0.55, True, scale),
                }
                both = []
                for _ in range(repeats):
                    t0 = time.perf_counter()
                    est.estimate_tips(frame, tips, 0.0)
                    both.append(time.perf_counter() - t0)
                med, p95 = _ms(total)
                rows.append(
                    BenchRow(
                        size,
                        est.backend,
                        est.threads,
                        med,
                        p95,
                        _ms(pre)[0],
                        _ms(net)[0],
                        _ms(head)[0],
                        _ms(single)[0],
                        _ms(guard)[0],
                        est.mc_draws,
                        *_ms(both),
                    )
                )
    return rows


def main(args: argparse.Namespace) -> int:
    from perception.errors import InvalidConfig
    from perception.runtime.estimator import BACKENDS

    try:
        sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
        threads = tuple(int(s) for s in str(args.threads).split(",") if s.strip())
    except ValueError:
        raise InvalidConfig(
            "sizes/threads", (args.sizes, args.threads), "comma-separated integers, e.g. 128,384"
        ) from None
    backends = [b.strip() for b in args.backends.split(",") if b.strip()]
    for b in backends:
        if b not in BACKENDS or b == "auto":
            raise InvalidConfig("backends", b, "torch, onnx and/or onnx-int8")
    if args.repeats < 1:
        raise InvalidConfig("repeats", args.repeats, ">= 1")
    rows = bench(sizes, backends, args.repeats, args.frame_px, args.model, threads)
    out = {
        "cpu_count": os.cpu_count(),
        "frame_px": args.frame_px,
        "batch": 1,
        "repeats": args.repeats,
        "model": args.model or "random weights",
        "target_median_ms": 15.0,
        "results": [r._asdict() for r in rows],
    }
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"per-prediction latency, batch 1, frame {args.frame_px} px")
    print(
        f"{'size':>5} {'backend':>8} {'thr':>3} {'median':>8} {'p95':>8} {'pre':>6} {'net':>7} "
        f"{'head K':>7} {'head 1':>7} {'2 tips':>7}  [ms]"
    )
    for r in rows:
        print(
            f"{r.size_px:>5} {r.backend:>8} {r.threads:>3} {r.median_ms:8.2f} {r.p95_ms:8.2f} "
            f"{r.preprocess_ms:6.2f} {r.network_ms:7.2f} {r.head_mc_ms:7.2f} "
            f"{r.head_single_ms:7.2f} {r.two_tips_median_ms:7.2f}"
        )
    return 0
