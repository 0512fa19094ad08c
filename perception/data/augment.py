"""The paper's training augmentations with OpenCV (section 2.2), seeded.

Rotation up to +-20 deg, shifts up to 20 % of width/height, shear, zoom in/out up to 20 %,
horizontal flip, brightness +-20 %. Geometric parts compose into one affine warp (one
interpolation); borders replicate the edge pixels (Keras `fill_mode="nearest"`). The paper's
brightness gain saturates; `brightness_clips=False` caps the gain where the brightest pixel
reaches 255 instead, so the shading the force is read from keeps its shape.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from perception.errors import ImageFormatError, InvalidConfig

__all__ = ["AUGMENT_PRESETS", "AugmentConfig", "augment"]


@dataclass(frozen=True)
class AugmentConfig:
    """Ranges of each augmentation; each is drawn uniformly in [-x, +x] (zoom: 1 +- x)."""

    rotation_deg: float = 20.0
    shift_fraction: float = 0.2
    shear_deg: float = 10.0  # the paper gives no value; Keras' shear_range is in degrees
    zoom_fraction: float = 0.2
    horizontal_flip: bool = True
    brightness_fraction: float = 0.2
    brightness_clips: bool = True  # False: the gain stops where the brightest pixel is 255

    def __post_init__(self) -> None:
        for name, hi in (
            ("rotation_deg", 180.0),
            ("shift_fraction", 1.0),
            ("shear_deg", 45.0),
            ("zoom_fraction", 0.9),
            ("brightness_fraction", 1.0),
        ):
            v = getattr(self, name)
            if not 0.0 <= v <= hi:
                raise InvalidConfig(name, v, f"in [0, {hi}]")


AUGMENT_PRESETS = {
    "paper": AugmentConfig(),
    # rotation and mirror only: shift, shear and zoom move and rescale the indentation a tip
    # crop reads force from, and the brightness gain saturates the highlights of brightly lit
    # frames (the shipped robot-view model misses Red most under bright light, train and test)
    "rigid": AugmentConfig(
        shift_fraction=0.0, shear_deg=0.0, zoom_fraction=0.0, brightness_fraction=0.0
    ),
    # rigid, plus a gain that never clips: the robot-view model reads bright sequences low and
    # dark ones high at the top of the range (Red-band bias vs the light draw: r = -0.66 over
    # the 17 validation and test sequences that reach Red)
    "rigid-light": AugmentConfig(
        shift_fraction=0.0,
        shear_deg=0.0,
        zoom_fraction=0.0,
        brightness_fraction=0.4,
        brightness_clips=False,
    ),
}
"""Named augmentation ranges (`silsim train --augment-preset`)."""


def augment(image: np.ndarray, rng: np.random.Generator, config: AugmentConfig) -> np.ndarray:
    """One random augmentation of an RGB uint8 (H, W, 3) image; same shape and dtype. A 4th
    channel (OF-2's flow magnitude) takes the geometric part only, never the brightness."""
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4):
        raise ImageFormatError("augment", image.shape, str(image.dtype), "uint8 (H, W, 3 or 4)")
    h, w = image.shape[:2]
    c = config
    angle = math.radians(rng.uniform(-c.rotation_deg, c.rotation_deg))
    shear = math.radians(rng.uniform(-c.shear_deg, c.shear_deg))
    zoom = rng.uniform(1.0 - c.zoom_fraction, 1.0 + c.zoom_fraction)
    tx = rng.uniform(-c.shift_fraction, c.shift_fraction) * w
    ty = rng.uniform(-c.shift_fraction, c.shift_fraction) * h
    flip = c.horizontal_flip and rng.random() < 0.5
    gain = rng.uniform(1.0 - c.brightness_fraction, 1.0 + c.brightness_fraction)
    # A = T(centre + shift) . R . Shear . Zoom . Flip . T(-centre)
    cos, sin = math.cos(angle), math.sin(angle)
    rot = np.array([[cos, -sin], [sin, cos]])
    shr = np.array([[1.0, math.tan(shear)], [0.0, 1.0]])
    lin = rot @ shr @ np.diag([zoom * (-1.0 if flip else 1.0), zoom])
    centre = np.array([(w - 1) / 2.0, (h - 1) / 2.0])
    offset = centre + np.array([tx, ty]) - lin @ centre
    matrix = np.hstack([lin, offset[:, None]])
    out = cv2.warpAffine(
        image, matrix, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )
    rgb = out[..., :3]
    if not c.brightness_clips:
        gain = min(gain, 255.0 / max(int(rgb.max()), 1))
    rgb = cv2.convertScaleAbs(rgb, alpha=gain)  # saturating x gain
    return rgb if out.shape[2] == 3 else np.dstack([rgb, out[..., 3]])
