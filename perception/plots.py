"""PNG plots (matplotlib, Agg backend): training curve, evaluation figures, stress table."""

from __future__ import annotations

import os
from collections.abc import Sequence

__all__ = ["plot_training_curve"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str) -> str:
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def plot_training_curve(history: Sequence, path: str) -> str:
    """Loss (MSE) and MAE per epoch, train vs validation, log scale."""
    plt = _pyplot()
    ep = [r.epoch for r in history]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.plot(ep, [r.train_loss for r in history], "b-", label="train")
    a.plot(ep, [r.val_loss for r in history], "r-", label="validation")
    a.set(xlabel="epoch", ylabel="MSE loss [N²]", yscale="log", title="loss")
    b.plot(ep, [r.train_mae_n for r in history], "b-", label="train")
    b.plot(ep, [r.val_mae_n for r in history], "r-", label="validation")
    b.set(xlabel="epoch", ylabel="MAE [N]", yscale="log", title="mean absolute error")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend()
    return _save(fig, path)


