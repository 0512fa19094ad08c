"""PNG plots of a run: forces (true vs estimated, band shading, warnings), haptic commands,
RCM errors and port clearances over time. matplotlib (Agg) is imported when called."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from robot.geometry import SIDES
from teleop.metrics import columns
from teleop.outputs import OutputDir

__all__ = ["PLOTS", "write_plots"]

PLOTS = ("forces.png", "haptic_cmd.png", "rcm.png")


def _shade_bands(ax, green_max_n: float, red_min_n: float, top_n: float) -> None:
    ax.axhspan(0.0, green_max_n, color="tab:green", alpha=0.08, lw=0)
    ax.axhspan(green_max_n, red_min_n, color="gold", alpha=0.12, lw=0)
    ax.axhspan(red_min_n, max(top_n, red_min_n + 0.5), color="tab:red", alpha=0.10, lw=0)


def write_plots(
    out: OutputDir,
    rows: Sequence[tuple],
    *,
    title: str,
    green_max_n: float,
    red_min_n: float,
    prefix: str = "",
) -> list[str]:
    """Write the three PNGs into `out` (names prefixed by `prefix`); returns their names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = ["t_s", "rcm_error_camera_m", "port_clearance_camera_m"]
    for s in SIDES:
        names += [
            f"force_true_{s}_n", f"force_est_{s}_n", f"shown_{s}", f"warning_{s}",
            f"haptic_cmd_{s}_n", f"rcm_error_{s}_m", f"port_clearance_{s}_m",
        ]  # fmt: skip
    c = columns(rows, names)
    t = c["t_s"]
    written = []

    def save(fig, name: str) -> None:
        part = out.partial_path(prefix + name)
        fig.savefig(part, dpi=90, format="png")
        plt.close(fig)
        out.commit(part, prefix + name)
        written.append(prefix + name)

    top = max(6.0, float(np.nanmax([c[f"force_true_{s}_n"].max() for s in SIDES])) + 0.5)
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax, s in zip(axes, SIDES, strict=True):
        _shade_bands(ax, green_max_n, red_min_n, top)
        ax.plot(t, c[f"force_true_{s}_n"], color="k", lw=1.2, label="true")
        est = np.where(c[f"shown_{s}"] > 0, c[f"force_est_{s}_n"], np.nan)
        ax.plot(t, est, color="tab:blue", lw=1.2, label="estimate shown")
        w = c[f"warning_{s}"] > 0
        if w.any():
            ax.fill_between(t, 0, top, where=w, color="tab:red", alpha=0.25, lw=0,
                            label="warning (High/Unknown)")  # fmt: skip
        ax.set_ylim(0, top)
        ax.set_ylabel(f"{s} force [N]")
        ax.legend(loc="upper left", fontsize=8)
    axes[0].set_title(f"{title}: true vs estimated force (bands shaded)")
    axes[-1].set_xlabel("time [s]")
    save(fig, "forces.png")

    fig, ax = plt.subplots(figsize=(9, 3.5))
    for s, col in zip(SIDES, ("tab:purple", "tab:orange"), strict=True):
        ax.plot(t, c[f"haptic_cmd_{s}_n"], color=col, lw=1.2, label=f"{s} rendered force")
        w = c[f"warning_{s}"] > 0
        ax.plot(t[w], np.full(int(w.sum()), -0.4 if s == "left" else -0.8), "|", color=col,
                ms=6, label=f"{s} warning")  # fmt: skip
    ax.set_ylabel("virtual Omega 7 force [N]")
    ax.set_xlabel("time [s]")
    ax.set_title(f"{title}: haptic command and warnings")
    ax.legend(loc="upper left", fontsize=8)
    save(fig, "haptic_cmd.png")

    fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    for s in SIDES:
        axes[0].plot(t, c[f"rcm_error_{s}_m"] * 1e3, lw=1, label=s)
        axes[1].plot(t, c[f"port_clearance_{s}_m"] * 1e3, lw=1, label=s)
    axes[0].plot(t, c["rcm_error_camera_m"] * 1e3, lw=1, label="camera")
    axes[1].plot(t, c["port_clearance_camera_m"] * 1e3, lw=1, label="camera")
    axes[0].axhline(0.5, color="tab:red", ls="--", lw=0.8, label="0.5 mm bound")
    axes[0].set_ylabel("dynamic RCM error [mm]")
    axes[1].set_ylabel("port clearance [mm]")
    axes[1].set_xlabel("time [s]")
    axes[0].set_title(f"{title}: RCM errors and port clearance")
    for ax in axes:
        ax.legend(loc="upper right", fontsize=8)
    save(fig, "rcm.png")
    return written
