"""MC-dropout on the regression head, on a backbone embedding (numpy in, numpy out).

The backbone runs once per frame (torch or onnxruntime); the head (Dropout -> Dense(1024,
ReLU) -> Dropout -> Dense(1)) is a few matrix products, so sampling it K times costs ~1 ms
and gives identical numbers whichever backend made the embedding. The estimate is the head
without dropout (the usual weight-scaling approximation of the MC mean, deterministic); sigma
is the standard deviation of the K dropout samples [N].
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from perception.errors import UnknownChoice

__all__ = ["HEAD_ENGINES", "HeadWeights", "McResult", "head_weights", "mc_head"]

HEAD_ENGINES = ("numpy", "torch")


class HeadWeights(NamedTuple):
    """Head parameters as float32 arrays: fc1 (1024, 1280), b1 (1024,), fc2 (1024,), b2 ()."""

    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: float
    dropout_p: float


class McResult(NamedTuple):
    """Deterministic head output (N,) [N] and MC-dropout std (N,) [N]."""

    force_n: np.ndarray
    sigma_n: np.ndarray


def head_weights(model) -> HeadWeights:
    """Copy the head of a ForceRegressor into numpy (float32)."""
    head = model.head
    return HeadWeights(
        head.fc1.weight.detach().float().cpu().numpy().copy(),
        head.fc1.bias.detach().float().cpu().numpy().copy(),
        head.fc2.weight.detach().float().cpu().numpy()[0].copy(),
        float(head.fc2.bias.detach().float().cpu().numpy()[0]),
        float(head.p),
    )


def mc_head(
    embedding: np.ndarray,
    weights: HeadWeights,
    samples: int,
    rng: np.random.Generator,
    engine: str = "numpy",
) -> McResult:
    """Head on embeddings (N, 1280): dropout-free output and the std over `samples` draws.

    Dropout masks always come from `rng` (numpy), so seeded runs repeat and both engines see
    the same masks. `engine` "torch" (the estimator's) runs the products in torch's pool,
    "numpy" in numpy's OpenBLAS, whose threads fight torch's for two loaded cores (measured
    1.5-8 ms instead of 0.3 ms for one head). The engines agree to float32 rounding.
    """
    if engine not in HEAD_ENGINES:  # a typo must not silently pick the slow engine
        raise UnknownChoice("head engine", engine, HEAD_ENGINES)
    emb = np.ascontiguousarray(embedding, np.float32)
    n, d = emb.shape
    p = weights.dropout_p
    keep = np.float32(1.0 - p)
    sampling = samples >= 2 and p > 0.0
    m1 = (rng.random((samples, n, d), dtype=np.float32) < keep) / keep if sampling else None
    m2 = (rng.random((samples, n, 1024), dtype=np.float32) < keep) / keep if sampling else None
    if engine == "torch":
        force, draws = _head_torch(emb, weights, m1, m2)
    else:
        force, draws = _head_numpy(emb, weights, m1, m2)
    if draws is None:
        return McResult(force.astype(np.float64), np.zeros(n))
    return McResult(force.astype(np.float64), draws.astype(np.float64).std(axis=0, ddof=1))


def _head_numpy(emb, w, m1, m2):
    if m1 is None:
        return np.maximum(emb @ w.w1.T + w.b1, 0.0) @ w.w2 + w.b2, None
    k, n, d = m1.shape
    # One ((1 + K) * N, d) GEMM for the dropout-free rows and the K inverted-dropout draws
    # (as torch): w1 is read once, and a broadcast (K, N, d) @ (d, H) matmul skips BLAS.
    x = np.concatenate([emb, (emb[None] * m1).reshape(k * n, d)])
    h = np.maximum(x @ w.w1.T + w.b1, 0.0)
    return h[:n] @ w.w2 + w.b2, (h[n:].reshape(k, n, -1) * m2) @ w.w2 + w.b2


def _head_torch(emb, w, m1, m2):
    import torch

    t = torch.from_numpy
    w1, b1, w2 = t(w.w1), t(w.b1), t(w.w2)
    with torch.inference_mode():
        e = t(emb)
        if m1 is None:
            return (torch.relu(e @ w1.T + b1) @ w2 + w.b2).numpy(), None
        k, n, d = m1.shape
        x = torch.cat([e, (e[None] * t(m1)).reshape(k * n, d)])  # as _head_numpy: one GEMM
        h = torch.relu(torch.addmm(b1, x, w1.T))
        draws = (h[n:].reshape(k, n, -1) * t(m2)) @ w2 + w.b2
        return (h[:n] @ w2 + w.b2).numpy(), draws.numpy()
