"""A tiny synthetic force dataset written with DatasetWriter: a disc whose radius encodes force."""

from __future__ import annotations

import cv2
import numpy as np

from perception.data.dataset import DatasetWriter

VIEWS = ("frontal", "lateral", "oblique")
PX_PER_M = 1000.0
"""Image scale of every synthetic frame [px/m]: a 24.5 mm half-width ROI is 49 px."""


def disc_image(force_n: float, size_px: int, rng: np.random.Generator, view: str) -> np.ndarray:
    """Pink tissue, a darker disc of radius growing with force, a grey tool bar; RGB uint8."""
    base = np.array([190, 110, 110], np.float64) * rng.uniform(0.9, 1.1)
    img = np.empty((size_px, size_px, 3), np.float64)
    img[:] = base
    img += rng.normal(0.0, 4.0, img.shape)
    shift = {"frontal": 0.0, "lateral": 0.08, "oblique": -0.08}[view] * size_px
    c = (int(size_px / 2 + shift), int(size_px / 2))
    radius = round(size_px * (0.08 + 0.06 * force_n))
    cv2.circle(img, c, radius, (120.0, 40.0, 50.0), -1)
    cv2.line(img, (0, 0), c, (150.0, 150.0, 155.0), max(2, size_px // 12))
    return np.clip(img, 0, 255).astype(np.uint8)


def responsive_model(frames, config):
    """A fresh ForceRegressor (NetworkConfig `config`, eval mode) whose readout varies with
    the crop, unlike a fresh or two-epoch net's: BatchNorm statistics of `frames` (RGB uint8;
    a fresh net's (0, 1) would read every crop alike) and a 100 x scaled readout."""
    import torch

    from perception.model.network import ForceRegressor

    torch.manual_seed(0)
    model = ForceRegressor(config)
    for bn in model.modules():
        if isinstance(bn, torch.nn.BatchNorm2d):
            bn.momentum = None  # the plain average: here, the statistics of these crops
    with torch.no_grad():
        model.train()(torch.stack([torch.from_numpy(f).permute(2, 0, 1) / 255 for f in frames]))
        model.head.fc2.weight.mul_(100.0)
    return model.eval()


def write_synthetic(
    root,
    n_sequences: int = 8,
    frames_per_sequence: int = 8,
    size_px: int = 48,
    seed: int = 0,
    regime: str | None = None,
) -> list[str]:
    """Write sequences of a force ramp held at levels in 0-5 N; returns the sequence ids.

    Depth is 2 mm/N; with `regime="cross-specimen"` each sequence gets its own stiffness
    (depth per newton x0.7-1.3), as the generator's regime would.
    """
    rng = np.random.default_rng(seed)
    ids = []
    with DatasetWriter(root, image_size_px=size_px) as writer:
        meta = {"generator": "tests.perception.synthetic", "seed": seed}
        writer.set_meta(**meta, **({"regime": regime} if regime else {}))
        for s in range(n_sequences):
            compliance = rng.uniform(0.7, 1.3) if regime == "cross-specimen" else 1.0
            seq = f"seq{s:03d}"
            view = VIEWS[s % len(VIEWS)]
            peak = rng.uniform(1.0, 5.0)
            for k in range(frames_per_sequence):
                force = peak * k / max(1, frames_per_sequence - 1)
                u = (
                    size_px / 2
                    + {"frontal": 0.0, "lateral": 0.08, "oblique": -0.08}[view] * size_px
                )
                writer.add(
                    disc_image(force, size_px, rng, view),
                    force,
                    seq,
                    view,
                    k / 6.0,
                    tool="tip",
                    tip_px=(float(int(u)), float(size_px // 2)),  # the disc's centre pixel
                    tip_px_per_m=PX_PER_M,
                    depth_m=0.002 * compliance * force,
                )
            writer.mark_complete(seq)
            ids.append(seq)
    return ids
