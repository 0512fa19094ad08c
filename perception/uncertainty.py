"""MC-dropout on the regression head, in numpy, on a backbone embedding.

The backbone runs once per frame (torch or onnxruntime); the head (Dropout -> Dense(1024,
ReLU) -> Dropout -> Dense(1)) is a few matrix products, so sampling it K times costs ~1 ms
and gives identical numbers whichever backend made the embedding. The estimate is the head
without dropout (the usual weight-scaling approximation of the MC mean, deterministic); sigma
is the standard deviation of the K dropout samples [N].
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["HeadWeights", "McResult", "head_weights", "mc_head"]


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
    embedding: np.ndarray, weights: HeadWeights, samples: int, rng: np.random.Generator
) -> McResult:
    """Head on embeddings (N, 1280): dropout-free output and the std over `samples` draws."""
    emb = np.asarray(embedding, np.float32)
    w1, b1, w2, b2, p = weights
    hidden = np.maximum(emb @ w1.T + b1, 0.0)
    force = hidden @ w2 + b2
    if samples < 2 or p == 0.0:
        return McResult(force.astype(np.float64), np.zeros(len(emb)))
    keep = np.float32(1.0 - p)
    n = emb.shape[0]
    # Inverted dropout, as torch: kept units scaled by 1/keep.
    m1 = (rng.random((samples, n, emb.shape[1]), dtype=np.float32) < keep) / keep
    h = np.maximum(np.einsum("snd,hd->snh", emb[None] * m1, w1, optimize=True) + b1, 0.0)
    m2 = (rng.random(h.shape, dtype=np.float32) < keep) / keep
    draws = (h * m2) @ w2 + b2  # (samples, N)
    return McResult(force.astype(np.float64), draws.std(axis=0, ddof=1).astype(np.float64))
