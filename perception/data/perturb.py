"""Controlled image perturbations for stress tests (the paper's section 3.1), seeded.

smoke (alpha 0.2/0.4/0.6): a smooth, noise-modulated grey-white layer whose blend weight
averages alpha. blood (5/10/20 % coverage): dark-red random spline smears. glare (3/6/12 %):
saturated (255) specular highlights. occlusion (5/10/20 %): an instrument-grey shaft from the
border or a tissue-coloured flap. motion_blur (3/7/11 px): a line kernel in a random direction.
Coverage-type perturbations grow in small steps until the target is reached, so the achieved
fraction lands within a few percent of it (`Perturbed.achieved` reports the measured value).
"""

from __future__ import annotations

import itertools
import math
from typing import NamedTuple

import cv2
import numpy as np

from perception.errors import ImageFormatError, InvalidConfig, UnknownChoice

__all__ = ["PERTURBATIONS", "Perturbed", "motion_blur_kernel", "perturb"]

PERTURBATIONS: dict[str, tuple[float, ...]] = {
    "smoke": (0.2, 0.4, 0.6),
    "blood": (0.05, 0.10, 0.20),
    "glare": (0.03, 0.06, 0.12),
    "occlusion": (0.05, 0.10, 0.20),
    "motion_blur": (3, 7, 11),
}


class Perturbed(NamedTuple):
    """A perturbed RGB uint8 image, its kind and level, and the achieved level (measured)."""

    image: np.ndarray
    kind: str
    level: float
    achieved: float


def _smooth_noise(h: int, w: int, rng: np.random.Generator, cells: int = 6) -> np.ndarray:
    grid = rng.random((cells, cells)).astype(np.float32)
    return cv2.resize(grid, (w, h), interpolation=cv2.INTER_CUBIC).clip(0.0, 1.0)


def _smoke(img: np.ndarray, alpha: float, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    h, w = img.shape[:2]
    weight = 0.5 + _smooth_noise(h, w, rng)
    a = np.clip(alpha * weight / weight.mean(), 0.0, 1.0)[..., None]
    colour = np.array([215.0, 215.0, 220.0]) * rng.uniform(0.95, 1.05)
    out = img.astype(np.float32) * (1.0 - a) + colour * a
    return np.clip(out, 0, 255).astype(np.uint8), float(a.mean())


def _spline(rng: np.random.Generator, h: int, w: int, n: int = 40) -> np.ndarray:
    """A random smooth curve (quadratic Bezier through 3 random points), (n, 2) in pixels."""
    p = rng.uniform([0, 0], [w, h], (3, 2))
    s = np.linspace(0, 1, n)[:, None]
    return (1 - s) ** 2 * p[0] + 2 * (1 - s) * s * p[1] + s**2 * p[2]


def _grow_strokes(
    h: int, w: int, target: float, rng: np.random.Generator, width_frac: float
) -> np.ndarray:
    """Binary mask of spline strokes drawn segment by segment until `target` coverage."""
    mask = np.zeros((h, w), np.uint8)
    goal = target * h * w
    for _ in range(200):
        curve = _spline(rng, h, w).astype(np.int32)
        thick = max(1, round(width_frac * min(h, w) * rng.uniform(0.6, 1.4)))
        for a, b in itertools.pairwise(curve):
            cv2.line(mask, tuple(map(int, a)), tuple(map(int, b)), 1, thick, cv2.LINE_8)
            if mask.sum() >= goal:
                return mask
    return mask


def _blood(img: np.ndarray, coverage: float, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    h, w = img.shape[:2]
    mask = _grow_strokes(h, w, coverage, rng, width_frac=0.04).astype(bool)
    colour = np.array([115.0, 8.0, 12.0]) * rng.uniform(0.8, 1.1)
    out = img.astype(np.float32)
    shade = 0.9 + 0.2 * _smooth_noise(h, w, rng, 10)[..., None]
    blood = np.clip(colour * shade, 0, 255)
    out[mask] = 0.1 * out[mask] + 0.9 * blood[mask]
    return np.clip(out, 0, 254).astype(np.uint8), float(mask.mean())


def _glare(img: np.ndarray, area: float, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    h, w = img.shape[:2]
    out = img.copy()
    core = np.zeros((h, w), np.uint8)
    halo = np.zeros((h, w), np.float32)
    goal = area * h * w
    max_blob = max(4.0, goal / 3.0)
    for _ in range(500):
        remaining = goal - float(core.sum())
        if remaining <= 0.5:
            break
        blob = min(max_blob, remaining)
        aspect = rng.uniform(0.4, 1.0)
        a = max(1.0, math.sqrt(blob / (math.pi * aspect)))
        centre = (int(rng.uniform(0, w)), int(rng.uniform(0, h)))
        axes = (max(1, round(a)), max(1, round(a * aspect)))
        angle = float(rng.uniform(0, 180))
        cv2.ellipse(halo, centre, (axes[0] * 2, axes[1] * 2), angle, 0, 360, 1.0, -1)
        trial = core.copy()
        cv2.ellipse(trial, centre, axes, angle, 0, 360, 1, -1)
        if trial.sum() - goal > max(2.0, 0.05 * goal):  # would overshoot: try a smaller one
            max_blob = max(1.0, max_blob / 2)
            continue
        core = trial
    halo = cv2.GaussianBlur(halo, (0, 0), max(1.0, min(h, w) / 100))[..., None] * 0.5
    lit = img.astype(np.float32) * (1 - halo) + 250.0 * halo
    out = np.clip(lit, 0, 254).astype(np.uint8)  # only the cores reach 255
    out[core.astype(bool)] = 255
    return out, float(core.mean())


def _occlusion(img: np.ndarray, area: float, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    h, w = img.shape[:2]
    mask = np.zeros((h, w), np.uint8)
    goal = area * h * w
    if rng.random() < 0.5:  # instrument shaft entering from the border
        colour = np.array([150.0, 152.0, 158.0]) * rng.uniform(0.85, 1.1)
        side = rng.integers(4)
        start = [
            (rng.uniform(0, w), 0.0),
            (rng.uniform(0, w), h - 1.0),
            (0.0, rng.uniform(0, h)),
            (w - 1.0, rng.uniform(0, h)),
        ][side]
        target = (rng.uniform(0.3, 0.7) * w, rng.uniform(0.3, 0.7) * h)
        d = np.subtract(target, start)
        d /= np.linalg.norm(d)
        thick = max(2, round(goal / (0.8 * math.hypot(h, w))))
        p0 = np.array(start)
        for step in range(1, 4 * (h + w)):
            p1 = p0 + d * step * 0.5
            cv2.line(mask, tuple(int(v) for v in p0), tuple(int(v) for v in p1), 1, thick)
            if mask.sum() >= goal:
                break
    else:  # tissue-coloured flap: a disc grown until its area is reached
        colour = np.median(img.reshape(-1, 3), axis=0) * rng.uniform(0.85, 1.0)
        centre = (int(rng.uniform(0.2, 0.8) * w), int(rng.uniform(0.2, 0.8) * h))
        for r in range(1, 2 * max(h, w)):
            mask[:] = 0
            cv2.circle(mask, centre, r, 1, -1)
            if mask.sum() >= goal:
                break
    m = mask.astype(bool)
    out = img.copy()
    texture = 0.92 + 0.16 * _smooth_noise(h, w, rng, 12)[..., None]
    out[m] = np.clip(colour * texture, 0, 255).astype(np.uint8)[m]
    return out, float(m.mean())


def motion_blur_kernel(length_px: int, angle_rad: float) -> np.ndarray:
    """Normalised line kernel (L, L) through the centre: L pixels along its dominant axis
    (the line spans the whole kernel, the usual "kernel length" of motion blur)."""
    k = np.zeros((length_px, length_px), np.float32)
    c = (length_px - 1) / 2.0
    cos, sin = math.cos(angle_rad), math.sin(angle_rad)
    scale = c / max(abs(cos), abs(sin))
    dx, dy = cos * scale, sin * scale
    p0 = (round(c - dx), round(c - dy))
    p1 = (round(c + dx), round(c + dy))
    cv2.line(k, p0, p1, 1.0, 1, cv2.LINE_8)
    return k / k.sum()


def _blur(img: np.ndarray, length: float, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    n = round(length)
    if n < 1 or n % 2 == 0:
        raise InvalidConfig("motion_blur length_px", length, "an odd integer >= 1")
    kernel = motion_blur_kernel(n, float(rng.uniform(0, math.pi)))
    out = cv2.filter2D(img, -1, kernel, borderType=cv2.BORDER_REFLECT)
    return out, float(n)


_FUNCS = {
    "smoke": _smoke,
    "blood": _blood,
    "glare": _glare,
    "occlusion": _occlusion,
    "motion_blur": _blur,
}


def perturb(image: np.ndarray, kind: str, level: float, rng: np.random.Generator) -> Perturbed:
    """Apply one perturbation at `level` (alpha, area fraction or kernel length [px])."""
    if kind not in _FUNCS:
        raise UnknownChoice("perturbation", kind, list(PERTURBATIONS))
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ImageFormatError("perturb", image.shape, str(image.dtype), "uint8 (H, W, 3)")
    if kind != "motion_blur" and not 0.0 < level < 1.0:
        raise InvalidConfig(f"{kind} level", level, "a fraction in (0, 1)")
    out, achieved = _FUNCS[kind](image, float(level), rng)
    return Perturbed(out, kind, float(level), achieved)
