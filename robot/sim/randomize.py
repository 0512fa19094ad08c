"""Domain randomisation that costs no recompile: edits mjModel fields in place.

Hooks: camera pose jitter (`cam_pos`/`cam_quat`), light intensity (40-150 % of nominal) and
colour (`light_diffuse`/`light_specular`), tissue colour and specularity (`mat_rgba`,
`mat_specular`, `mat_shininess`), tissue stiffness (`TissueHandle.set_stiffness`, within
`YOUNG_RANGE_PA` / `FOUNDATION_SCALE_RANGE`), and, when `RandomizationConfig.optics` is set,
the endoscope's lens and sensor (barrel distortion, vignetting, white balance, sensor noise:
robot.sim.optics) on the renderer passed in. Every draw starts from the nominal values, so
draws do not accumulate; `restore()` puts the nominal model (and lens) back. Stiffness
changes physics: draw it between episodes (before the tool touches the tissue), not
mid-contact.

Optics are off in `RandomizationConfig()` (the images tests compare stay as they were) and
on in `DATASET_RANDOMIZATION`, the configuration data sets use.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from robot.errors import InvalidSimOption
from robot.sim.optics import OpticsConfig
from robot.sim.render import EndoscopeRenderer
from robot.sim.tissue import FOUNDATION_SCALE_RANGE, YOUNG_RANGE_PA, TissueHandle

__all__ = [
    "DATASET_RANDOMIZATION",
    "DomainRandomizer",
    "OpticsRanges",
    "RandomizationConfig",
    "RandomizationSample",
]


def _check_range(name: str, rng: tuple[float, float], lo: float, hi: float) -> None:
    if not (lo <= rng[0] <= rng[1] <= hi):
        raise InvalidSimOption(name, rng, f"(low, high) with {lo} <= low <= high <= {hi}")


@dataclass(frozen=True)
class OpticsRanges:
    """Ranges of the lens and sensor draws (uniform; robot.sim.optics.OpticsConfig fields).

    Barrel distortion is drawn as the corner's compression c (the image corner's radius
    shrinks by c: D(r_c) = (1 - c) r_c) and set as OpenCV's k1 = -c / r_c^2 for the camera's
    field (r_c = sqrt(2) tan(fovy / 2)), so the range means the same at every field of view
    and every draw is a monotone lens (c < 1/3); c 0.05-0.25 magnifies the centre 1.05-1.33x.
    Vignetting loses 10-50 % at the corner; white balance gains 1 +- 8 % on red and blue
    (green fixed); read noise 0.5-3 DN and shot noise 1-6 DN at full scale (of 255).
    """

    corner_compression_range: tuple[float, float] = (0.05, 0.25)
    vignetting_range: tuple[float, float] = (0.1, 0.5)
    vignetting_power_range: tuple[float, float] = (1.5, 3.0)
    white_balance_spread: float = 0.08
    noise_read_range_dn: tuple[float, float] = (0.5, 3.0)
    noise_shot_range_dn: tuple[float, float] = (1.0, 6.0)

    def __post_init__(self) -> None:
        _check_range("optics.corner_compression_range", self.corner_compression_range, 0.0, 0.3)
        _check_range("optics.vignetting_range", self.vignetting_range, 0.0, 0.9)
        _check_range("optics.vignetting_power_range", self.vignetting_power_range, 0.5, 8.0)
        if not 0 <= self.white_balance_spread <= 0.3:
            raise InvalidSimOption(
                "optics.white_balance_spread", self.white_balance_spread, "in [0, 0.3]"
            )
        _check_range("optics.noise_read_range_dn", self.noise_read_range_dn, 0.0, 50.0)
        _check_range("optics.noise_shot_range_dn", self.noise_shot_range_dn, 0.0, 50.0)

    def draw(self, rng: np.random.Generator, fovy_deg: float) -> OpticsConfig:
        """One lens for a camera of vertical field `fovy_deg` [deg]."""
        if not 10.0 <= fovy_deg <= 150.0:
            raise InvalidSimOption("fovy_deg", fovy_deg, "in [10, 150] deg")
        r_c2 = 2.0 * math.tan(math.radians(fovy_deg) / 2) ** 2
        c = float(rng.uniform(*self.corner_compression_range))
        wb = 1.0 + rng.uniform(-1, 1, 3) * self.white_balance_spread
        wb[1] = 1.0
        return OpticsConfig(
            distortion_k=(max(-c / r_c2, -0.6), 0.0, 0.0),
            vignetting=float(rng.uniform(*self.vignetting_range)),
            vignetting_power=float(rng.uniform(*self.vignetting_power_range)),
            white_balance_rgb=tuple(float(g) for g in wb),  # type: ignore[arg-type]
            noise_read_dn=float(rng.uniform(*self.noise_read_range_dn)),
            noise_shot_dn=float(rng.uniform(*self.noise_shot_range_dn)),
            seed=int(rng.integers(2**31)),
        )


@dataclass(frozen=True)
class RandomizationConfig:
    """Ranges of the randomised quantities (uniform draws; SI units, scales x nominal)."""

    cam_pos_jitter_m: float = 0.002
    cam_rot_jitter_rad: float = 0.05
    light_intensity_range: tuple[float, float] = (0.4, 1.5)
    light_tint: float = 0.08
    tissue_rgb_scale_range: tuple[float, float] = (0.85, 1.1)
    tissue_specular_range: tuple[float, float] = (0.3, 0.8)
    tissue_shininess_range: tuple[float, float] = (0.5, 0.95)
    young_range_pa: tuple[float, float] = YOUNG_RANGE_PA
    foundation_scale_range: tuple[float, float] = FOUNDATION_SCALE_RANGE
    optics: OpticsRanges | None = None
    """Lens and sensor draws (None: the renderer's lens is left alone)."""

    def __post_init__(self) -> None:
        if not 0 <= self.cam_pos_jitter_m <= 0.01:
            raise InvalidSimOption("cam_pos_jitter_m", self.cam_pos_jitter_m, "in [0, 0.01] m")
        if not 0 <= self.cam_rot_jitter_rad <= 0.3:
            raise InvalidSimOption("cam_rot_jitter_rad", self.cam_rot_jitter_rad, "in [0, 0.3]")
        _check_range("light_intensity_range", self.light_intensity_range, 0.4, 1.5)
        if not 0 <= self.light_tint <= 0.3:
            raise InvalidSimOption("light_tint", self.light_tint, "in [0, 0.3]")
        _check_range("tissue_rgb_scale_range", self.tissue_rgb_scale_range, 0.5, 1.5)
        _check_range("tissue_specular_range", self.tissue_specular_range, 0.0, 1.0)
        _check_range("tissue_shininess_range", self.tissue_shininess_range, 0.0, 1.0)
        _check_range("young_range_pa", self.young_range_pa, *YOUNG_RANGE_PA)
        _check_range("foundation_scale_range", self.foundation_scale_range, *FOUNDATION_SCALE_RANGE)
        if self.optics is not None and not isinstance(self.optics, OpticsRanges):
            raise InvalidSimOption("optics", self.optics, "an OpticsRanges or None")


DATASET_RANDOMIZATION = RandomizationConfig(optics=OpticsRanges())
"""What data sets draw: every hook of `RandomizationConfig()` plus the endoscope's optics."""


class RandomizationSample(NamedTuple):
    """What one draw set (for the record / dataset metadata)."""

    cam_offset_m: np.ndarray
    """Per camera position offset [m], (n_cameras, 3)."""
    cam_rot_rad: np.ndarray
    """Per camera rotation vector in its own frame [rad], (n_cameras, 3)."""
    light_intensity: float
    """Brightness scale of every light's diffuse and specular (x nominal)."""
    light_rgb: np.ndarray
    """Colour tint drawn per channel, before each light is renormalised to its nominal sum."""
    tissue_rgb_scale: np.ndarray
    tissue_specular: float
    tissue_shininess: float
    young_pa: float | None
    foundation_scale: float | None
    optics: OpticsConfig | None = None
    """The lens drawn (None: optics not randomised)."""


class DomainRandomizer:
    """Draws and applies randomisations on a compiled model; seeded draws are reproducible."""

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        cameras: Sequence[str],
        lights: Sequence[str],
        tissue_material: str | Sequence[str] = "tissue",
        tissue: TissueHandle | None = None,
        config: RandomizationConfig | None = None,
        renderer: EndoscopeRenderer | None = None,
    ) -> None:
        self.model, self.config, self.tissue = model, config or RandomizationConfig(), tissue
        self.renderer = renderer
        if self.config.optics is not None and renderer is None:
            raise InvalidSimOption("renderer", None, "the EndoscopeRenderer whose lens to draw")
        self._nominal_optics = renderer.optics if renderer is not None else None

        def ids(kind: mujoco.mjtObj, names: Sequence[str], what: str, count: int) -> np.ndarray:
            out = []
            for n in names:
                i = mujoco.mj_name2id(model, kind, n)
                if i < 0:
                    valid = [mujoco.mj_id2name(model, kind, k) for k in range(count)]
                    raise InvalidSimOption(what, n, valid)
                out.append(i)
            return np.array(out, dtype=np.int64)

        self.cam_ids = ids(mujoco.mjtObj.mjOBJ_CAMERA, cameras, "camera", model.ncam)
        if self.config.optics is not None and not len(self.cam_ids):
            raise InvalidSimOption("cameras", list(cameras), "at least one camera for the lens")
        self.light_ids = ids(mujoco.mjtObj.mjOBJ_LIGHT, lights, "light", model.nlight)
        # Several materials (shell + the wall around it) get the same draw: no seam.
        names = [tissue_material] if isinstance(tissue_material, str) else list(tissue_material)
        self.mat_id = ids(mujoco.mjtObj.mjOBJ_MATERIAL, names, "material", model.nmat)
        self._nominal = {
            "cam_pos": model.cam_pos[self.cam_ids].copy(),
            "cam_quat": model.cam_quat[self.cam_ids].copy(),
            "light_diffuse": model.light_diffuse[self.light_ids].copy(),
            "light_specular": model.light_specular[self.light_ids].copy(),
            "mat_rgba": model.mat_rgba[self.mat_id].copy(),
            "mat_specular": model.mat_specular[self.mat_id].copy(),
            "mat_shininess": model.mat_shininess[self.mat_id].copy(),
        }
        self._nominal_stiffness = (tissue.young_pa, tissue.foundation_scale) if tissue else None

    def apply(
        self, seed: int | np.random.Generator, *, stiffness: bool = True
    ) -> RandomizationSample:
        """Draw every randomised quantity from `seed` and write it into the model."""
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        cfg, m, nom = self.config, self.model, self._nominal
        nc = len(self.cam_ids)
        offset = rng.uniform(-1, 1, (nc, 3)) * cfg.cam_pos_jitter_m
        rotvec = rng.uniform(-1, 1, (nc, 3)) * cfg.cam_rot_jitter_rad
        for k, cid in enumerate(self.cam_ids):
            m.cam_pos[cid] = nom["cam_pos"][k] + offset[k]
            angle = float(np.linalg.norm(rotvec[k]))
            dq = np.array([1.0, 0.0, 0.0, 0.0])
            if angle > 0:
                mujoco.mju_axisAngle2Quat(dq, rotvec[k] / angle, angle)
            q = np.zeros(4)
            mujoco.mju_mulQuat(q, nom["cam_quat"][k], dq)  # rotation in the camera's own frame
            m.cam_quat[cid] = q
        intensity = float(rng.uniform(*cfg.light_intensity_range))
        tint = 1.0 + rng.uniform(-1, 1, 3) * cfg.light_tint
        # The tint changes the colour only: each light's diffuse keeps its nominal channel sum,
        # so `intensity` alone sets the brightness (within 40-150 % of nominal).
        tinted = nom["light_diffuse"] * tint
        total, tinted_total = nom["light_diffuse"].sum(axis=1), tinted.sum(axis=1)
        keep = np.divide(total, tinted_total, out=np.ones_like(total), where=tinted_total > 0)
        m.light_diffuse[self.light_ids] = tinted * (intensity * keep)[:, None]
        m.light_specular[self.light_ids] = nom["light_specular"] * intensity
        rgb = rng.uniform(*cfg.tissue_rgb_scale_range, 3)
        m.mat_rgba[self.mat_id, :3] = np.clip(nom["mat_rgba"][:, :3] * rgb, 0.0, 1.0)
        spec = float(rng.uniform(*cfg.tissue_specular_range))
        shin = float(rng.uniform(*cfg.tissue_shininess_range))
        m.mat_specular[self.mat_id], m.mat_shininess[self.mat_id] = spec, shin
        young = found = None
        # Draw stiffness even when not applied, so the other draws do not depend on the flag.
        y_draw = float(rng.uniform(*cfg.young_range_pa))
        f_draw = float(rng.uniform(*cfg.foundation_scale_range))
        if stiffness and self.tissue is not None:
            young, found = y_draw, f_draw
            self.tissue.set_stiffness(young, found)
        optics = None
        if cfg.optics is not None and self.renderer is not None:  # drawn last: others unchanged
            # One lens for every camera: fitted to the widest field (valid for the others).
            optics = cfg.optics.draw(rng, float(m.cam_fovy[self.cam_ids].max()))
            self.renderer.set_optics(optics)
        return RandomizationSample(
            offset, rotvec, intensity, tint, rgb, spec, shin, young, found, optics
        )

    def restore(self) -> None:
        """Put every randomised field back to its nominal value."""
        m, nom = self.model, self._nominal
        m.cam_pos[self.cam_ids] = nom["cam_pos"]
        m.cam_quat[self.cam_ids] = nom["cam_quat"]
        m.light_diffuse[self.light_ids] = nom["light_diffuse"]
        m.light_specular[self.light_ids] = nom["light_specular"]
        m.mat_rgba[self.mat_id] = nom["mat_rgba"]
        m.mat_specular[self.mat_id] = nom["mat_specular"]
        m.mat_shininess[self.mat_id] = nom["mat_shininess"]
        if self.tissue is not None and self._nominal_stiffness is not None:
            self.tissue.set_stiffness(*self._nominal_stiffness)
        if self.config.optics is not None and self.renderer is not None:
            self.renderer.set_optics(self._nominal_optics)
