"""TCN-5: a causal 5-frame temporal convolution head on the CNN's (frozen) embedding.

Input: the embeddings of a frame and the 4 frames before it in its sequence (stride 1; the
first frames repeat the sequence's first), standardised per dimension on the training part.
Head: Dropout -> Conv1d(1280, 64, 3) -> ReLU -> Conv1d(64, 64, 3) -> ReLU -> Linear(64, 1):
the two valid convolutions see exactly the 5 frames, nothing later (causal). Trained as the
CNN (MSE, Adam, early stopping 10 epochs with the best weights restored, plateau x0.5 after
5), seeded (initialisation and shuffles).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["WINDOW", "causal_windows", "train_tcn5"]

WINDOW = 5


def causal_windows(
    order: Mapping[str, Sequence[int]], window: int = WINDOW
) -> dict[int, list[int]]:
    """For every index, the `window` indices ending at it in its sequence's time order
    (repeating the sequence's first index before its start)."""
    out: dict[int, list[int]] = {}
    for idx in order.values():
        idx = list(idx)
        for k, i in enumerate(idx):
            out[i] = [idx[max(0, k - window + 1 + j)] for j in range(window)]
    return out


def _model(dim: int, hidden: int, dropout_p: float):
    import torch

    return torch.nn.Sequential(
        torch.nn.Dropout(dropout_p),
        torch.nn.Conv1d(dim, hidden, 3),
        torch.nn.ReLU(),
        torch.nn.Conv1d(hidden, hidden, 3),
        torch.nn.ReLU(),
        torch.nn.Flatten(),
        torch.nn.Linear(hidden, 1),
    )


def train_tcn5(
    emb: Mapping[int, np.ndarray],
    windows: Mapping[int, list[int]],
    y: Mapping[int, float],
    train: Sequence[int],
    val: Sequence[int],
    predict: Sequence[int],
    seed: int,
    epochs: int = 100,
    patience: int = 10,
    lr: float = 1e-3,
    batch: int = 64,
    hidden: int = 64,
) -> tuple[np.ndarray, int]:
    """Train on `train` (early stopping on `val`); forces [N] of `predict` and epochs run."""
    import torch

    keys = sorted(emb)
    row = {k: r for r, k in enumerate(keys)}
    table = np.stack([emb[k] for k in keys]).astype(np.float32)
    tr_rows = [row[i] for i in train]
    mean, std = table[tr_rows].mean(0), table[tr_rows].std(0) + 1e-6
    table = torch.from_numpy((table - mean) / std)

    def tensors(idx: Sequence[int]):
        w = torch.tensor([[row[j] for j in windows[i]] for i in idx], dtype=torch.long)
        return w, torch.tensor([y.get(i, math.nan) for i in idx], dtype=torch.float32)

    def inputs(w):  # (N, 5) rows -> (N, 1280, 5): channels = embedding, length = time
        return table[w].transpose(1, 2)

    torch.manual_seed(seed)
    g = torch.Generator().manual_seed(seed)
    model = _model(table.shape[1], hidden, 0.2)
    w_tr, y_tr = tensors(train)
    w_va, y_va = tensors(val)
    with torch.no_grad():
        model[-1].bias.fill_(float(y_tr.mean()))
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.ReduceLROnPlateau(opt, factor=0.5, patience=5, min_lr=1e-6)
    best, best_state, wait, run = math.inf, None, 0, 0
    for _ in range(epochs):
        run += 1
        model.train()
        perm = torch.randperm(len(w_tr), generator=g)
        for a in range(0, len(perm), batch):
            b = perm[a : a + batch]
            if len(b) < 2:
                continue
            loss = torch.nn.functional.mse_loss(model(inputs(w_tr[b])).squeeze(1), y_tr[b])
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
        model.eval()
        with torch.no_grad():
            val_loss = float(torch.nn.functional.mse_loss(model(inputs(w_va)).squeeze(1), y_va))
        sched.step(val_loss)
        if val_loss < best:
            best, best_state, wait = val_loss, copy.deepcopy(model.state_dict()), 0
        else:
            wait += 1
            if wait >= patience:
                break
    if best_state is not None:
        model.load_state_dict(best_state)
    model.eval()
    w_pr, _ = tensors(predict)
    with torch.no_grad():
        return model(inputs(w_pr)).squeeze(1).double().numpy(), run
