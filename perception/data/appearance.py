"""Appearance randomisation for training: haze, stains, highlights and cut-outs, seeded.

The stress perturbations (perception.data.perturb) are what surgery puts between the camera
and the tissue: smoke, blood, glare, occluders. A network trained on clean frames reads them
as force (measured on the robot-view model: MAE 0.9-2.1 N under smoke, blood and glare at
their middle level). This module shows training the same kinds of nuisance, drawn by other
generators with their own shapes, colours and ranges, so the stress test still measures
generalisation to perturbations the network has not seen drawn that way:

- haze: a light, tinted layer over the image, weighted by blurred white noise (perturb's
  smoke: cubic-interpolated cells, one grey-white colour);
- stains: filled random polygons of dark red to brown, opaque to translucent (perturb's
  blood: spline strokes);
- highlights: soft Gaussian spots that saturate at their centre (perturb's glare: hard
  ellipses with a halo);
- cut-outs: a rotated rectangle of metal grey or of the image's own mean colour (perturb's
  occlusion: a border-entering shaft or a disc).

Each sample gets one of them with probability `probability`, at a level drawn uniformly up
to its maximum. The kind is drawn uniformly, or in proportion to `kind_weights` (one weight per
kind of `APPEARANCE_KINDS`): haze weighted up for a model that must read through smoke.
Images are RGB uint8 (H, W, 3); the output has the same shape and dtype.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from perception.errors import ImageFormatError, InvalidConfig

__all__ = ["APPEARANCE_KINDS", "AppearanceConfig", "randomize_appearance"]

APPEARANCE_KINDS = ("haze", "stains", "highlights", "cutouts")


@dataclass(frozen=True)
class AppearanceConfig:
    """Probability of a nuisance per sample and each kind's largest level."""

    probability: float = 0.5
    haze_alpha_max: float = 0.7
    stain_coverage_max: float = 0.3
    highlight_area_max: float = 0.15
    cutout_area_max: float = 0.3
    kind_weights: tuple[float, ...] | None = None  # per APPEARANCE_KINDS; None: uniform

    def __post_init__(self) -> None:
        for name in (
            "probability",
            "haze_alpha_max",
            "stain_coverage_max",
            "highlight_area_max",
            "cutout_area_max",
        ):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise InvalidConfig(name, v, "in [0, 1]")
        w = self.kind_weights
        if w is not None and (
            len(w) != len(APPEARANCE_KINDS)
            or not all(math.isfinite(x) and x >= 0 for x in w)
            or sum(w) <= 0
        ):
            raise InvalidConfig(
                "kind_weights",
                w,
                f"{len(APPEARANCE_KINDS)} weights >= 0, not all 0 ({', '.join(APPEARANCE_KINDS)})",
            )


def _blurred_noise(h: int, w: int, rng: np.random.Generator) -> np.ndarray:
    """Smooth field in [0, 1]: white noise blurred over about a quarter of the image."""
    field = cv2.GaussianBlur(rng.random((h, w)).astype(np.float32), (0, 0), max(h, w) / 8)
    lo, hi = float(field.min()), float(field.max())
    return (field - lo) / max(hi - lo, 1e-6)


def _haze(img: np.ndarray, level: float, rng: np.random.Generator) -> np.ndarray:
    h, w = img.shape[:2]
    weight = level * (0.4 + 1.2 * _blurred_noise(h, w, rng))[..., None]
    tint = rng.uniform([170.0, 165.0, 160.0], [250.0, 245.0, 250.0])
    out = img.astype(np.float32) * (1.0 - weight.clip(0, 1)) + tint * weight.clip(0, 1)
    return out.clip(0, 255).astype(np.uint8)


def _stains(img: np.ndarray, level: float, rng: np.random.Generator) -> np.ndarray:
    h, w = img.shape[:2]
    mask = np.zeros((h, w), np.uint8)
    goal = level * h * w
    for _ in range(20):
        if mask.sum() >= goal:
            break
        centre = rng.uniform([0, 0], [w, h])
        radius = rng.uniform(0.05, 0.25) * min(h, w)
        angles = np.sort(rng.uniform(0, 2 * np.pi, int(rng.integers(4, 9))))
        radii = radius * rng.uniform(0.4, 1.0, angles.size)
        pts = centre + np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)
        cv2.fillPoly(mask, [pts.round().astype(np.int32)], 1)
    colour = rng.uniform([60.0, 0.0, 0.0], [150.0, 45.0, 35.0])
    opacity = rng.uniform(0.6, 1.0)
    m = mask.astype(bool)
    out = img.astype(np.float32)
    out[m] = (1.0 - opacity) * out[m] + opacity * colour
    return out.clip(0, 255).astype(np.uint8)


def _highlights(img: np.ndarray, level: float, rng: np.random.Generator) -> np.ndarray:
    h, w = img.shape[:2]
    light = np.zeros((h, w), np.float32)
    n = int(rng.integers(1, 5))
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    for _ in range(n):
        cx, cy = rng.uniform(0, w), rng.uniform(0, h)
        # a spot's saturated core (light >= 1: r^2 <= 2 ln2 sigma^2) covers level / n
        sigma = max(0.3, np.sqrt(level * h * w / (n * np.pi * 2 * np.log(2))))
        light += 2.0 * np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * sigma**2))
    a = light.clip(0, 1)[..., None]
    out = img.astype(np.float32) * (1.0 - a) + 255.0 * a
    return out.clip(0, 255).astype(np.uint8)


def _cutout(img: np.ndarray, level: float, rng: np.random.Generator) -> np.ndarray:
    h, w = img.shape[:2]
    area = level * h * w
    aspect = rng.uniform(0.15, 1.0)
    side = np.sqrt(area / aspect)
    box = ((rng.uniform(0, w), rng.uniform(0, h)), (side, side * aspect), rng.uniform(0, 180))
    mask = np.zeros((h, w), np.uint8)
    cv2.fillPoly(mask, [cv2.boxPoints(box).round().astype(np.int32)], 1)
    if rng.random() < 0.5:
        colour = rng.uniform(110.0, 190.0) * np.array([1.0, 1.01, 1.04])
    else:
        colour = img.reshape(-1, 3).mean(axis=0) * rng.uniform(0.8, 1.1)
    out = img.copy()
    out[mask.astype(bool)] = colour.clip(0, 255).astype(np.uint8)
    return out


_KINDS: tuple[tuple[str, Callable[..., np.ndarray]], ...] = (
    ("haze_alpha_max", _haze),
    ("stain_coverage_max", _stains),
    ("highlight_area_max", _highlights),
    ("cutout_area_max", _cutout),
)


def randomize_appearance(
    image: np.ndarray, rng: np.random.Generator, config: AppearanceConfig
) -> np.ndarray:
    """With probability `config.probability`, one nuisance of a random kind and level."""
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ImageFormatError("appearance", image.shape, str(image.dtype), "uint8 (H, W, 3)")
    if rng.random() >= config.probability:
        return image
    w = config.kind_weights
    if w is None:  # the uniform draw of runs made before weights existed, unchanged
        kind = int(rng.integers(len(_KINDS)))
    else:
        kind = int(rng.choice(len(_KINDS), p=np.asarray(w, float) / sum(w)))
    field, apply = _KINDS[kind]
    level = float(rng.uniform(0.0, getattr(config, field)))
    return apply(image, level, rng)
