"""Endoscope optics applied to a rendered pinhole frame: barrel distortion, vignetting, white
balance and sensor noise; and the projection of a 3D point through the same lens.

Distortion model: OpenCV's radial model (``cv2.projectPoints`` with distortion coefficients
``(k1, k2, 0, 0, k3)``): an undistorted normalised image point x_u (x right, y up, the camera
looking along its -z, as MuJoCo's) with r^2 = |x_u|^2 lands at
``x_d = x_u (1 + k1 r^2 + k2 r^4 + k3 r^6)``, pixel ``u = c + f x_d``, ``v = c - f y_d``
(``c = (size - 1) / 2``: pixel centres at integers, v down). Barrel distortion is k1 < 0.
The output's focal length f is chosen so its corners show the rendered pinhole frame's
corners (fovy is the render's field of view): no black corners, the centre magnified by
f / f_pinhole = r_c / D(r_c) (r_c the corner's undistorted radius), the edges' middles
slightly cropped. `project_point` and `opencv_intrinsics` give pixel positions for that
image.

Vignetting: brightness x ``1 - vignetting (rho / rho_corner)^vignetting_power`` (rho the
distance from the image centre). White balance: per-channel gains (vignetting x white
balance is applied as one gain in steps of 1/128, at most 1.99). Noise: zero-mean Gaussian
of std ``sqrt(read^2 + shot^2 I / 255)`` DN (a Poisson-Gaussian sensor, I the pixel value in
DN). Drawing 0.4 M normal numbers per 384 px frame would cost more than the render, so a
lens draws one Gaussian field (`NOISE_PAD_PX` wider than the frame) from its seed and frame
k uses a window of it at an offset and sign drawn from (seed, k): reproducible, independent
per pixel within a frame, and 2 x 64^2 different windows before any repeats.

Lenses apply in that order (geometry, then light loss, colour gains, noise), then the image
is rounded back to uint8. cv2 is imported when a lens is built.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from robot.errors import InvalidSimOption

__all__ = [
    "NOISE_PAD_PX",
    "EndoscopeOptics",
    "OpticsConfig",
    "OpticsIntrinsics",
    "opencv_intrinsics",
    "project_point",
]


NOISE_PAD_PX = 64
"""How much wider (each axis) a lens's noise field is than its frame [px]."""


@dataclass(frozen=True)
class OpticsConfig:
    """Lens and sensor effects (all off by default: the frame is the pinhole render)."""

    distortion_k: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """OpenCV radial coefficients (k1, k2, k3); barrel: k1 < 0."""
    vignetting: float = 0.0
    """Brightness lost at the image corner (0: none) [fraction]."""
    vignetting_power: float = 2.0
    """How the loss grows with the distance from the centre (2: quadratic)."""
    white_balance_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)
    """Per-channel gains."""
    noise_read_dn: float = 0.0
    """Read-noise std [DN of 255]."""
    noise_shot_dn: float = 0.0
    """Shot-noise std at full scale [DN of 255] (it grows as the square root of the signal)."""
    seed: int = 0
    """Noise seed; frame k's noise comes from (seed, k)."""

    def __post_init__(self) -> None:
        def need(ok: bool, name: str, valid: str) -> None:
            if not ok:
                raise InvalidSimOption(f"optics.{name}", getattr(self, name), valid)

        k = self.distortion_k
        need(
            len(k) == 3 and all(math.isfinite(v) for v in k),
            "distortion_k",
            "three finite numbers (k1, k2, k3)",
        )
        need(-0.6 <= k[0] <= 0.0, "distortion_k", "k1 in [-0.6, 0] (barrel or none)")
        need(all(-0.5 <= v <= 0.5 for v in k[1:]), "distortion_k", "k2, k3 in [-0.5, 0.5]")
        need(0.0 <= self.vignetting <= 0.9, "vignetting", "in [0, 0.9]")
        need(0.5 <= self.vignetting_power <= 8.0, "vignetting_power", "in [0.5, 8]")
        wb = self.white_balance_rgb
        need(len(wb) == 3 and all(0.5 <= g <= 2.0 for g in wb), "white_balance_rgb", "3 x [0.5, 2]")
        need(0.0 <= self.noise_read_dn <= 50.0, "noise_read_dn", "in [0, 50] DN")
        need(0.0 <= self.noise_shot_dn <= 50.0, "noise_shot_dn", "in [0, 50] DN")

    @property
    def distorted(self) -> bool:
        return any(v != 0.0 for v in self.distortion_k)

    @property
    def photometric(self) -> bool:
        """True when vignetting, white balance or noise change pixel values."""
        return (
            self.vignetting > 0.0
            or any(g != 1.0 for g in self.white_balance_rgb)
            or self.noise_read_dn > 0.0
            or self.noise_shot_dn > 0.0
        )

    @property
    def identity(self) -> bool:
        return not (self.distorted or self.photometric)


def _radial(k: tuple[float, float, float], r: np.ndarray) -> np.ndarray:
    r2 = r * r
    return r * (1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[2])))


def _check_lens(k: tuple[float, float, float], r_corner: float) -> None:
    """The model must be monotone and barrel (D(r)/r non-increasing) up to the corner."""
    r = np.linspace(1e-4, r_corner, 512)
    d = _radial(k, r)
    ratio = d / r
    if not (np.all(np.diff(d) > 0) and np.all(np.diff(ratio) <= 1e-12) and d[-1] > 0):
        raise InvalidSimOption(
            "optics.distortion_k",
            k,
            f"monotone barrel distortion up to the frame's corner (undistorted radius "
            f"{r_corner:.3g}): D(r) increasing and D(r)/r non-increasing; try a smaller |k1|",
        )


class OpticsIntrinsics(NamedTuple):
    """Pinhole render and distorted output of one frame size [px]."""

    size_px: int
    f_render_px: float
    """Focal length of the rendered pinhole frame (from fovy)."""
    f_px: float
    """Focal length of the output image (= f_render_px without distortion)."""
    c_px: float
    """Principal point, both axes: (size - 1) / 2."""


def _intrinsics(fovy_deg: float, size_px: int, k: tuple[float, float, float]) -> OpticsIntrinsics:
    if not 10.0 <= fovy_deg <= 150.0:
        raise InvalidSimOption("fovy_deg", fovy_deg, "in [10, 150] deg")
    if not isinstance(size_px, int) or not 16 <= size_px <= 2048:
        raise InvalidSimOption("size_px", size_px, "an int in [16, 2048]")
    f_r = (size_px / 2) / math.tan(math.radians(fovy_deg) / 2)
    f = f_r
    if any(v != 0.0 for v in k):
        r_c = math.sqrt(2.0) * (size_px / 2) / f_r
        _check_lens(k, r_c)
        f = f_r * r_c / float(_radial(k, np.array(r_c)))
    return OpticsIntrinsics(size_px, f_r, f, (size_px - 1) / 2)


def opencv_intrinsics(
    fovy_deg: float, size_px: int, distortion_k: tuple[float, float, float] = (0.0, 0.0, 0.0)
) -> tuple[np.ndarray, np.ndarray]:
    """(K 3x3, dist (5,)) for OpenCV (its camera: x right, y down, z forward = MuJoCo's
    (x, -y, -z)) that reproduce `project_point` on the output image."""
    intr = _intrinsics(fovy_deg, size_px, tuple(distortion_k))
    K = np.array([[intr.f_px, 0.0, intr.c_px], [0.0, intr.f_px, intr.c_px], [0.0, 0.0, 1.0]])
    k1, k2, k3 = distortion_k
    return K, np.array([k1, k2, 0.0, 0.0, k3])


def project_point(
    T_world_cam: np.ndarray,
    fovy_deg: float,
    size_px: int,
    distortion_k: tuple[float, float, float],
    p_world: np.ndarray,
) -> np.ndarray:
    """Pixel (u, v) of world point(s) [m] in the output image (u right, v down, pixel centres
    at integers), through the lens `distortion_k`; NaN behind the camera. `T_world_cam`: the
    MuJoCo camera's pose (4x4, looking along its -z, +y up). Shape (..., 3) -> (..., 2)."""
    T = np.asarray(T_world_cam, dtype=float)
    if T.shape != (4, 4):
        raise InvalidSimOption("T_world_cam.shape", T.shape, "(4, 4)")
    k = tuple(float(v) for v in distortion_k)
    intr = _intrinsics(fovy_deg, size_px, k)  # type: ignore[arg-type]
    p = np.asarray(p_world, dtype=float)
    pc = (p - T[:3, 3]) @ T[:3, :3]  # R^T (p - t), row-wise
    depth = -pc[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        xu = np.where(depth > 0, pc[..., 0] / depth, np.nan)
        yu = np.where(depth > 0, pc[..., 1] / depth, np.nan)
    r2 = xu * xu + yu * yu
    scale = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[2]))
    u = intr.c_px + intr.f_px * xu * scale
    v = intr.c_px - intr.f_px * yu * scale
    return np.stack([u, v], axis=-1)


class EndoscopeOptics:
    """The lens for one frame size: `apply(image, index)` turns a rendered pinhole frame into
    the endoscope's image; `warp_labels` moves a label map (segmentation, depth) the same way.
    Builds its maps at construction (cv2), ~10 ms at 384 px."""

    def __init__(self, config: OpticsConfig, size_px: int, fovy_deg: float) -> None:
        import cv2

        self.config, self.size_px, self.fovy_deg = config, size_px, float(fovy_deg)
        self.intrinsics = intr = _intrinsics(fovy_deg, size_px, config.distortion_k)
        s = size_px
        uu, vv = np.meshgrid(np.arange(s, dtype=np.float64), np.arange(s, dtype=np.float64))
        self._maps = None
        self.source_x_px: np.ndarray | None = None
        """Per output pixel, where it samples the pinhole render (x) [px]; None: no warp."""
        self.source_y_px: np.ndarray | None = None
        if config.distorted:
            xd, yd = (uu - intr.c_px) / intr.f_px, (vv - intr.c_px) / intr.f_px
            rd = np.hypot(xd, yd)
            ru = rd.copy()
            k = config.distortion_k
            for _ in range(30):  # Newton on D(r_u) = r_d (monotone: checked above)
                r2 = ru * ru
                g = ru * (1 + r2 * (k[0] + r2 * (k[1] + r2 * k[2]))) - rd
                dg = 1 + r2 * (3 * k[0] + r2 * (5 * k[1] + r2 * 7 * k[2]))
                ru -= g / dg
            scale = np.divide(ru, rd, out=np.ones_like(rd), where=rd > 0)
            mx = (intr.c_px + intr.f_render_px * xd * scale).astype(np.float32)
            my = (intr.c_px + intr.f_render_px * yd * scale).astype(np.float32)
            self.source_x_px, self.source_y_px = mx, my
            self._maps = cv2.convertMaps(mx, my, cv2.CV_16SC2)
        self._gain = None
        c = config
        if c.vignetting > 0.0 or any(g != 1.0 for g in c.white_balance_rgb):
            rho = np.hypot(uu - intr.c_px, vv - intr.c_px) / (math.sqrt(2.0) * s / 2)
            vig = 1.0 - c.vignetting * rho**c.vignetting_power
            gain = vig[..., None] * np.asarray(c.white_balance_rgb)
            self._gain = np.clip(np.round(gain * 128.0), 0, 255).astype(np.uint8)
        self._noise = None
        if c.noise_read_dn > 0.0 or c.noise_shot_dn > 0.0:
            rng = np.random.default_rng([c.seed, 2**31])  # frame draws use (seed, k), k < 2^31
            n = s + NOISE_PAD_PX
            self._noise = rng.standard_normal((n, n, 3), dtype=np.float32)
            level = np.arange(256, dtype=np.float64)
            std = np.sqrt(c.noise_read_dn**2 + (c.noise_shot_dn**2 / 255.0) * level)
            self._noise_std = std.astype(np.float32)

    def apply(self, image: np.ndarray, index: int = 0) -> np.ndarray:
        """The endoscope image (uint8 HxWx3, a new array) of rendered frame `index`."""
        import cv2

        img = np.ascontiguousarray(image, dtype=np.uint8)
        if self._maps is not None:
            img = cv2.remap(img, *self._maps, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        if self._gain is not None:
            img = cv2.multiply(img, self._gain, scale=1.0 / 128.0)
        if self._noise is not None:
            rng = np.random.default_rng([self.config.seed, int(index)])
            dy, dx = (int(v) for v in rng.integers(0, NOISE_PAD_PX + 1, 2))
            sign = 1.0 if rng.random() < 0.5 else -1.0
            s = self.size_px
            std = cv2.LUT(img, self._noise_std)
            noise = cv2.multiply(std, self._noise[dy : dy + s, dx : dx + s], scale=sign)
            img = cv2.add(img, noise, dtype=cv2.CV_8U)  # rounded, saturated
        return img if img is not image else image.copy()

    def warp_labels(self, labels: np.ndarray) -> np.ndarray:
        """A per-pixel label or depth map (HxW or HxWxC, int or float) moved like `apply`
        moves pixels (nearest neighbour: labels stay labels)."""
        import cv2

        if self._maps is None:
            return np.array(labels)
        arr = np.asarray(labels)
        out = cv2.remap(
            arr.astype(np.float32),
            self.source_x_px,
            self.source_y_px,
            cv2.INTER_NEAREST,
            borderMode=cv2.BORDER_REPLICATE,
        )
        return out.astype(arr.dtype).reshape(arr.shape)
