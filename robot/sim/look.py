"""How the tissue and the endoscope's light are drawn: named looks from `looks.toml`.

A look is visual only (no physics field changes with it). Two are shipped:

- ``endoscope`` (the default of every scene): the shell and the wall around it render as one
  watertight MuJoCo skin whose vertices follow the flex each frame (cubic interpolation of
  the vertex displacements, so the dent is smooth; normals recomputed per frame, so shading
  and highlights follow it); the texture's colour sits in the material, so the lens light
  stays below saturation and specular highlights go white; the lens light falls off with
  distance.
- ``reference``: the renderer before the skin (the flex's own faces, a separate wall mesh,
  a white material under the coloured texture, no fall-off): kept to measure against.

Why the colour moves into the material: MuJoCo's classic renderer lights per vertex and
clamps the lit colour to 1 before it multiplies the texture. Under a white material and a
full-strength light, every surface within ~28 deg of facing the lens clamps to the same
colour, so a dent changes nothing but the texture's position, and the specular term (added
before the clamp) disappears.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, fields
from functools import cache
from pathlib import Path

import numpy as np

from robot.errors import InvalidSimOption

__all__ = [
    "LOOKS_PATH",
    "TissueLook",
    "light_attenuation",
    "load_look",
    "look_names",
    "split_texture_colour",
]

LOOKS_PATH = Path(__file__).with_name("looks.toml")
"""The shipped looks (one TOML table per look, fields of `TissueLook`)."""

_SURFACES = ("flex", "skin")
_INTERPOLATIONS = ("cubic", "linear")


@dataclass(frozen=True)
class TissueLook:
    """Drawing options of the tissue and the endoscope light (dimensionless unless named)."""

    name: str = "endoscope"
    surface: str = "skin"
    """"skin": one watertight skin over the shell (and the wall); "flex": the flex's faces."""
    detail_cell_m: float = 0.0009
    """Largest skin cell within `detail_half_width_m` of the centre [m] (where a tool dents)."""
    detail_half_width_m: float = 0.012
    coarse_subdivisions: int = 2
    """Skin cells per shell-axis cell farther out (per axis)."""
    interpolation: str = "cubic"
    """How skin vertices between shell vertices move: "cubic" (Catmull-Rom, C1) or "linear"."""
    surround_cell_m: float = 0.006
    """First cell of the wall around the shell [m]; cells grow x`surround_growth` outwards."""
    surround_growth: float = 1.3
    tissue_specular: float = 0.8
    tissue_shininess: float = 0.7
    colour_in_material: bool = True
    """Move the texture's colour into the material (see the module docstring)."""
    light_diffuse_scale: float = 0.7
    """The scene's lens-light diffuse colour times this."""
    light_specular: float | None = 0.6
    """Specular strength of the lens light (None: the scene's own)."""
    light_falloff: float = 0.7
    """Share of inverse-square fall-off at the working distance (0: none, 1: pure 1/d^2)."""
    exposure_max: float = 2.0
    """Bench views: the light is scaled by 1 / sin(elevation) (the tissue at the target as
    bright as seen head-on, like an endoscope's auto-exposure), at most this much (1: off)."""
    cull_above_lens: bool = True
    """The robot scene moves geoms the lens can never see (above it) out of the endoscope's
    render (robot.sim.render.ENDOSCOPE_HIDDEN_GROUP): same image, ~20 % less time."""

    def __post_init__(self) -> None:
        def need(ok: bool, name: str, valid: object) -> None:
            if not ok:
                raise InvalidSimOption(f"look.{name}", getattr(self, name), valid)

        need(self.surface in _SURFACES, "surface", list(_SURFACES))
        need(self.interpolation in _INTERPOLATIONS, "interpolation", list(_INTERPOLATIONS))
        need(0.0002 <= self.detail_cell_m <= 0.01, "detail_cell_m", "in [0.0002, 0.01] m")
        need(0.0 <= self.detail_half_width_m <= 0.1, "detail_half_width_m", "in [0, 0.1] m")
        value = self.coarse_subdivisions
        need(isinstance(value, int) and 1 <= value <= 8, "coarse_subdivisions", "an int in [1, 8]")
        need(0.001 <= self.surround_cell_m <= 0.05, "surround_cell_m", "in [0.001, 0.05] m")
        need(1.0 <= self.surround_growth <= 2.0, "surround_growth", "in [1, 2]")
        need(0.0 <= self.tissue_specular <= 1.0, "tissue_specular", "in [0, 1]")
        need(0.0 <= self.tissue_shininess <= 1.0, "tissue_shininess", "in [0, 1]")
        need(0.1 <= self.light_diffuse_scale <= 2.0, "light_diffuse_scale", "in [0.1, 2]")
        need(
            self.light_specular is None or 0.0 <= self.light_specular <= 1.0,
            "light_specular",
            "None (the scene's) or in [0, 1]",
        )
        need(0.0 <= self.light_falloff <= 1.0, "light_falloff", "in [0, 1]")
        need(1.0 <= self.exposure_max <= 4.0, "exposure_max", "in [1, 4]")


@cache
def _table() -> dict[str, dict]:
    with LOOKS_PATH.open("rb") as f:
        return tomllib.load(f)


def look_names() -> list[str]:
    """Names of the shipped looks."""
    return sorted(_table())


def load_look(name: str) -> TissueLook:
    """The shipped look `name` (raises with the valid names)."""
    table = _table()
    if name not in table:
        raise InvalidSimOption("look", name, look_names())
    known = {f.name for f in fields(TissueLook)}
    unknown = sorted(set(table[name]) - known)
    if unknown:
        raise InvalidSimOption(f"{LOOKS_PATH.name} [{name}] field", unknown[0], sorted(known))
    # TOML has no null: "scene" stands for None (the scene's own value).
    values = {k: None if v == "scene" else v for k, v in table[name].items()}
    return TissueLook(name=name, **values)


def light_attenuation(look: TissueLook, working_distance_m: float) -> tuple[float, float, float]:
    """MuJoCo light attenuation (constant, linear, quadratic): brightness 1 at the working
    distance [m], a `light_falloff` share of it falling off as 1/d^2."""
    if not 0.005 <= working_distance_m <= 1.0:
        raise InvalidSimOption("working_distance_m", working_distance_m, "in [0.005, 1] m")
    s = look.light_falloff
    return (1.0 - s, 0.0, s / working_distance_m**2)


def split_texture_colour(texture_rgb: np.ndarray) -> tuple[np.ndarray, tuple[float, float, float]]:
    """(texture / colour, colour): the colour is each channel's 99.5th percentile [0, 1], so
    material colour x new texture gives the old texture back (within 1/255, clipped above)."""
    img = np.asarray(texture_rgb)
    if img.ndim != 3 or img.shape[2] != 3:
        raise InvalidSimOption("texture_rgb.shape", img.shape, "(H, W, 3) uint8")
    top = np.maximum(np.percentile(img.reshape(-1, 3), 99.5, axis=0), 1.0)
    out = np.clip(img.astype(np.float32) * (255.0 / top) + 0.5, 0.0, 255.0).astype(np.uint8)
    colour = tuple(float(c) for c in top / 255.0)
    return out, colour  # type: ignore[return-value]
