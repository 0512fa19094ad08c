"""PNG plots (matplotlib, Agg backend): training curve, evaluation figures, stress table."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from haptics.bands import GREEN_MAX_N, RED_MIN_N

__all__ = [
    "plot_bland_altman",
    "plot_calibration",
    "plot_per_bin",
    "plot_perturbations",
    "plot_pred_vs_true",
    "plot_residual_over_time",
    "plot_training_curve",
]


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


_BANDS = (
    (0.0, GREEN_MAX_N, "#d9f2d9", "Green"),
    (GREEN_MAX_N, RED_MIN_N, "#fff3c4", "Yellow"),
    (RED_MIN_N, 5.5, "#f8d0d0", "Red"),
)


def _shade_bands(ax, vertical: bool = True) -> None:
    for lo, hi, colour, name in _BANDS:
        if vertical:
            ax.axvspan(lo, hi, color=colour, zorder=0, label=name)
        else:
            ax.axhspan(lo, hi, color=colour, zorder=0)


def plot_pred_vs_true(y: np.ndarray, p: np.ndarray, path: str, title: str = "") -> str:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5, 5))
    _shade_bands(ax)
    ax.plot([0, 5.5], [0, 5.5], "k--", lw=1, label="identity")
    ax.scatter(y, p, s=6, alpha=0.5, c="tab:blue", zorder=3)
    ax.set(
        xlabel="true force [N]",
        ylabel="estimated force [N]",
        xlim=(0, 5.5),
        ylim=(0, 5.5),
        title=title or "estimated vs true",
    )
    ax.legend(loc="upper left", fontsize=8)
    return _save(fig, path)


def plot_calibration(cal, path: str) -> str:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot([0, 5.5], [0, 5.5], "k--", lw=1, label="identity")
    ax.plot(cal.pred_mean_n, cal.true_mean_n, "o-", c="tab:red", label="deciles")
    ax.set(
        xlabel="mean estimated force [N]",
        ylabel="mean true force [N]",
        title=f"calibration: slope {cal.slope:.3f}, intercept {cal.intercept_n:.3f} N",
    )
    ax.grid(alpha=0.3)
    ax.legend()
    return _save(fig, path)


def plot_bland_altman(y: np.ndarray, p: np.ndarray, ba, path: str) -> str:
    plt = _pyplot()
    mean, diff = (p + y) / 2, p - y
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.scatter(mean, diff, s=6, alpha=0.5)
    for v, style, label in (
        (ba.bias_n, "-", f"bias {ba.bias_n:.3f} N"),
        (ba.loa_low_n, "--", f"LoA {ba.loa_low_n:.3f} N"),
        (ba.loa_high_n, "--", f"LoA {ba.loa_high_n:.3f} N"),
    ):
        ax.axhline(v, color="k", ls=style, lw=1, label=label)
    if np.isfinite(ba.prop_slope):
        xs = np.array([mean.min(), mean.max()])
        ax.plot(
            xs,
            ba.prop_slope * xs + ba.prop_intercept_n,
            "r-",
            lw=1,
            label=f"proportional bias {ba.prop_slope:.3f} N/N",
        )
    ax.set(
        xlabel="mean of estimate and truth [N]", ylabel="estimate - truth [N]", title="Bland-Altman"
    )
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_per_bin(bins: Sequence, path: str) -> str:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    _shade_bands(ax)
    centres = [(b.lo_n + b.hi_n) / 2 for b in bins]
    width = (bins[0].hi_n - bins[0].lo_n) * 0.4 if bins else 0.2
    ax.bar(np.subtract(centres, width / 2), [b.mae_n for b in bins], width, label="MAE")
    ax.bar(np.add(centres, width / 2), [b.rmse_n for b in bins], width, label="RMSE")
    ax.plot(centres, [b.bias_n for b in bins], "k.-", label="bias (estimate - truth)")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set(
        xlabel="true force bin [N]", ylabel="error [N]", title="error per force bin", xlim=(0, 5.5)
    )
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_residual_over_time(
    t: np.ndarray,
    y: np.ndarray,
    p: np.ndarray,
    seq: np.ndarray,
    path: str,
    margin_n: float = 0.1,
    max_sequences: int = 4,
) -> str:
    plt = _pyplot()
    names = list(dict.fromkeys(seq.tolist()))[:max_sequences]
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.2 * max(1, len(names))), squeeze=False)
    for ax, s in zip(axes[:, 0], names, strict=True):
        m = seq == s
        order = np.argsort(t[m])
        ax.axhspan(-margin_n, margin_n, color="0.9", label=f"+-{margin_n} N")
        ax.plot(t[m][order], (p[m] - y[m])[order], "b.-", ms=3, lw=0.8)
        ax.axhline(0, color="k", lw=0.5)
        ax.set(ylabel="residual [N]", title=f"sequence {s}")
    axes[-1, 0].set_xlabel("time [s]")
    return _save(fig, path)


def plot_perturbations(rows: Sequence[dict], path: str, clean_mae_n: float) -> str:
    plt = _pyplot()
    kinds = list(dict.fromkeys(r["kind"] for r in rows))
    fig, ax = plt.subplots(figsize=(8, 4))
    width = 0.25
    for j in range(3):
        vals = [
            next((r["mae_n"] for r in rows if r["kind"] == k and r["level_index"] == j), np.nan)
            for k in kinds
        ]
        labels = [
            next((r["level"] for r in rows if r["kind"] == k and r["level_index"] == j), "")
            for k in kinds
        ]
        bars = ax.bar(
            np.arange(len(kinds)) + (j - 1) * width, vals, width, label=["low", "middle", "high"][j]
        )
        for b, lab in zip(bars, labels, strict=True):
            ax.annotate(
                f"{lab:g}",
                (b.get_x() + b.get_width() / 2, b.get_height()),
                ha="center",
                va="bottom",
                fontsize=7,
            )
    ax.axhline(clean_mae_n, color="k", ls="--", lw=1, label=f"clean {clean_mae_n:.3f} N")
    ax.axhline(0.30, color="r", ls=":", lw=1, label="target 0.30 N (middle level)")
    ax.set_xticks(range(len(kinds)), kinds)
    ax.set(ylabel="MAE [N]", title="stress tests: MAE per perturbation and level")
    ax.legend(fontsize=8)
    return _save(fig, path)
