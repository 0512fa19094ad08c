"""Procedural mucosa texture: multi-octave pink noise plus dark-red vessel polylines.

Deterministic from a seed (numpy's PCG64 plus OpenCV drawing, both bit-exact), so the same
seed always gives the same texture and no image has to be shipped.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from robot.errors import InvalidSimOption

__all__ = ["MucosaTextureConfig", "mucosa_texture"]


@dataclass(frozen=True)
class MucosaTextureConfig:
    """Look of the generated mucosa.

    Colours are RGB in [0, 255]; `octaves` noise layers start at `base_cells` cells across
    and double each octave with amplitude halving (`persistence`).
    """

    size_px: int = 512
    octaves: int = 6
    base_cells: int = 4
    persistence: float = 0.55
    pink_dark_rgb: tuple[int, int, int] = (178, 86, 92)
    pink_light_rgb: tuple[int, int, int] = (236, 160, 158)
    vessel_rgb: tuple[int, int, int] = (112, 18, 30)
    n_vessels: int = 9
    vessel_width_px: tuple[int, int] = (1, 4)
    vessel_alpha: float = 0.75
    segment_px: float = 12.8

    def __post_init__(self) -> None:
        if not 16 <= self.size_px <= 4096:
            raise InvalidSimOption("size_px", self.size_px, "an int in [16, 4096]")
        if not 1 <= self.octaves <= 10:
            raise InvalidSimOption("octaves", self.octaves, "an int in [1, 10]")
        if not 1 <= self.base_cells <= self.size_px:
            raise InvalidSimOption("base_cells", self.base_cells, f"an int in [1, {self.size_px}]")
        if not 0.0 < self.persistence < 1.0:
            raise InvalidSimOption("persistence", self.persistence, "a float in (0, 1)")
        if self.n_vessels < 0:
            raise InvalidSimOption("n_vessels", self.n_vessels, "an int >= 0")
        lo, hi = self.vessel_width_px
        if not 1 <= lo <= hi:
            raise InvalidSimOption("vessel_width_px", self.vessel_width_px, "1 <= min <= max")
        if not 0.0 <= self.vessel_alpha <= 1.0:
            raise InvalidSimOption("vessel_alpha", self.vessel_alpha, "a float in [0, 1]")
        if not self.segment_px > 0:
            raise InvalidSimOption("segment_px", self.segment_px, "> 0")

    def scaled(self, factor: float, px_scale: float = 1.0) -> MucosaTextureConfig:
        """The same look over `factor` x the side, at `px_scale` x the pixels per mm.

        Features keep their physical size: noise cells scale with the side, vessel widths and
        segment lengths with the pixel density.
        """
        if not 1.0 <= factor <= 8.0:
            raise InvalidSimOption("factor", factor, "in [1, 8]")
        if not 0.25 <= px_scale <= 1.0:
            raise InvalidSimOption("px_scale", px_scale, "in [0.25, 1]")
        lo, hi = self.vessel_width_px
        return replace(
            self,
            size_px=round(self.size_px * factor * px_scale),
            base_cells=max(1, round(self.base_cells * factor)),
            n_vessels=round(self.n_vessels * factor * factor),
            vessel_width_px=(max(1, round(lo * px_scale)), max(1, round(hi * px_scale))),
            segment_px=self.segment_px * px_scale,
        )


def _noise(rng: np.random.Generator, cfg: MucosaTextureConfig) -> np.ndarray:
    """Fractal value noise in [0, 1], shape (size, size)."""
    size = cfg.size_px
    acc = np.zeros((size, size), np.float32)
    amp, total = 1.0, 0.0
    cells = cfg.base_cells
    for _ in range(cfg.octaves):
        grid = rng.random((cells + 1, cells + 1)).astype(np.float32)
        acc += amp * cv2.resize(grid, (size, size), interpolation=cv2.INTER_CUBIC)
        total += amp
        amp *= cfg.persistence
        cells = min(cells * 2, size)
    acc /= total
    lo, hi = np.percentile(acc, [1.0, 99.0])
    return np.clip((acc - lo) / max(hi - lo, 1e-6), 0.0, 1.0)


def _vessels(rng: np.random.Generator, cfg: MucosaTextureConfig) -> np.ndarray:
    """Vessel coverage mask in [0, 1]: meandering polylines that branch once or twice."""
    size = cfg.size_px
    mask = np.zeros((size, size), np.float32)
    lo, hi = cfg.vessel_width_px
    stack: list[tuple[np.ndarray, float, int, int]] = []
    for _ in range(cfg.n_vessels):
        start = rng.random(2) * size
        stack.append((start, float(rng.random() * 2 * np.pi), int(rng.integers(lo, hi + 1)), 0))
    while stack:
        p, heading, width, depth = stack.pop()
        n_seg = int(rng.integers(12, 30))
        step = cfg.segment_px
        pts = [p.copy()]
        for _ in range(n_seg):
            heading += float(rng.normal(0.0, 0.35))
            p = p + step * np.array([np.cos(heading), np.sin(heading)])
            pts.append(p.copy())
            if depth < 2 and width > 1 and rng.random() < 0.08:
                side = 1.0 if rng.random() < 0.5 else -1.0
                stack.append(
                    (p.copy(), heading + side * float(rng.uniform(0.4, 1.0)), width - 1, depth + 1)
                )
        poly = np.round(np.array(pts)).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(mask, [poly], False, 1.0, thickness=width, lineType=cv2.LINE_AA)
    return cv2.GaussianBlur(mask, (0, 0), sigmaX=0.8)


def mucosa_texture(seed: int, config: MucosaTextureConfig | None = None) -> np.ndarray:
    """A mucosa-like RGB texture, uint8 (size, size, 3), the same for the same seed."""
    cfg = config or MucosaTextureConfig()
    rng = np.random.default_rng(seed)
    base = _noise(rng, cfg)
    # Fine speckle (gland openings): a high-frequency octave, darker where it is low.
    speckle = cv2.resize(
        rng.random((cfg.size_px // 4, cfg.size_px // 4)).astype(np.float32),
        (cfg.size_px, cfg.size_px),
        interpolation=cv2.INTER_LINEAR,
    )
    shade = 0.92 + 0.08 * speckle
    alpha = cfg.vessel_alpha * _vessels(rng, cfg)
    keep = 1.0 - alpha
    img = np.empty((cfg.size_px, cfg.size_px, 3), np.uint8)
    for c in range(3):  # float32 per channel: a 1.7k texture in ~0.1 s
        dark, light = float(cfg.pink_dark_rgb[c]), float(cfg.pink_light_rgb[c])
        ch = (dark + (light - dark) * base) * shade * keep + float(cfg.vessel_rgb[c]) * alpha
        img[..., c] = np.clip(ch + 0.5, 0.0, 255.0).astype(np.uint8)
    return img
