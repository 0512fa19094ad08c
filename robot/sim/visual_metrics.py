"""What the endoscope image shows, measured: cracks in the tissue surface, and how strongly a
pressing tool changes the tissue around it (the deformation signal).

Both read MuJoCo segmentation renders (`EndoscopeRenderer.render_segmentation`), so no
colour has to be guessed: background pixels are those where nothing was drawn.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from robot.errors import InvalidSimOption
from robot.sim.optics import project_point
from robot.sim.render import EndoscopeRenderer

__all__ = [
    "CrackCount",
    "DeformationSignal",
    "crack_count",
    "deformation_signal",
    "near_point_mask",
    "tissue_mask",
    "tissue_outline_mask",
]

_OBJ_GEOM = int(mujoco.mjtObj.mjOBJ_GEOM)
_OBJ_FLEX = int(mujoco.mjtObj.mjOBJ_FLEX)
_OBJ_SKIN = int(mujoco.mjtObj.mjOBJ_SKIN)


class CrackCount(NamedTuple):
    """Background pixels inside the tissue's projected outline, and the outline's size [px]."""

    cracks: int
    outline_px: int


class DeformationSignal(NamedTuple):
    """Mean absolute pixel change [DN of 255, mean over RGB] over the tissue pixels within
    `radius_m` of the contact (tool pixels of either frame masked), per pressed frame."""

    force_n: tuple[float, ...]
    signal_dn: tuple[float, ...]
    pixels: tuple[int, ...]
    radius_m: float


def tissue_mask(model: mujoco.MjModel, seg: np.ndarray) -> np.ndarray:
    """Pixels showing the tissue surface: a skin, a flex, or the geom named "wall"."""
    kind, oid = seg[..., 1], seg[..., 0]
    wall = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wall")
    mask = (kind == _OBJ_SKIN) | (kind == _OBJ_FLEX)
    if wall >= 0:
        mask |= (kind == _OBJ_GEOM) & (oid == wall)
    return mask


def tissue_outline_mask(
    renderer: EndoscopeRenderer,
    data: mujoco.MjData,
    camera: str | int,
    body_id: int,
    half_width_m: float,
    height_m: float,
    erode_px: int = 2,
) -> np.ndarray:
    """Pixels inside the projected outline of the square tissue surface (half width
    `half_width_m` [m] at `height_m` along the body's +z), through the renderer's lens,
    eroded by `erode_px` so edge pixels do not count. Raises when a corner is behind the lens."""
    import cv2

    s = renderer.size_px
    t = np.linspace(-1.0, 1.0, 65)
    one = np.ones_like(t)
    edges = [np.stack([t, -one]), np.stack([one, t]), np.stack([-t, one]), np.stack([-one, -t])]
    local = np.concatenate(edges, axis=1).T * half_width_m  # counter-clockwise
    local = np.column_stack([local, np.full(len(local), height_m)])
    R = data.xmat[body_id].reshape(3, 3)
    world = data.xpos[body_id] + local @ R.T
    cid = renderer.camera_id(camera)
    lens = renderer.optics
    uv = project_point(
        renderer.T_world_camera(data, cid),
        float(renderer.model.cam_fovy[cid]),
        s,
        lens.distortion_k if lens is not None else (0.0, 0.0, 0.0),
        world,
    )
    if not np.isfinite(uv).all():
        raise InvalidSimOption("tissue outline", "behind the camera", "a view looking at it")
    # Filled on a canvas wider than the image, so the erosion also works where the outline
    # leaves the frame (cv2 pads with 1s otherwise), then cropped.
    pad = erode_px + 1
    mask = np.zeros((s + 2 * pad, s + 2 * pad), np.uint8)
    pts = np.round((np.clip(uv, -4 * s, 5 * s) + pad) * 16).astype(np.int32)
    cv2.fillPoly(mask, [pts], 1, lineType=cv2.LINE_8, shift=4)
    if erode_px > 0:
        mask = cv2.erode(mask, np.ones((2 * erode_px + 1, 2 * erode_px + 1), np.uint8))
    return mask[pad : pad + s, pad : pad + s].astype(bool)


def crack_count(
    renderer: EndoscopeRenderer,
    data: mujoco.MjData,
    camera: str | int,
    body_id: int,
    half_width_m: float,
    height_m: float,
) -> CrackCount:
    """Background pixels (nothing drawn) inside the tissue's projected outline: 0 when the
    surface is watertight (tools in front of it are drawn, so they do not count)."""
    seg = renderer.render_segmentation(data, camera)
    inside = tissue_outline_mask(renderer, data, camera, body_id, half_width_m, height_m)
    return CrackCount(int((inside & (seg[..., 0] == -1)).sum()), int(inside.sum()))


def near_point_mask(
    renderer: EndoscopeRenderer,
    data: mujoco.MjData,
    camera: str | int,
    point_w: np.ndarray,
    radius_m: float,
) -> np.ndarray:
    """Pixels whose visible surface point (from the depth render) lies within `radius_m` [m]
    of `point_w` [m] (the lens's distortion included)."""
    cid = renderer.camera_id(camera)
    depth = renderer.render_depth(data, cid).astype(np.float64)
    s = renderer.size_px
    fovy = float(renderer.model.cam_fovy[cid])
    f = (s / 2) / np.tan(np.radians(fovy) / 2)  # the pinhole render's focal length
    c = (s - 1) / 2
    lens = renderer.lens(cid)
    if lens is None or lens.source_x_px is None:
        v, u = np.mgrid[0:s, 0:s].astype(np.float64)
    else:  # where each output pixel was sampled from in the pinhole render
        u, v = lens.source_x_px.astype(np.float64), lens.source_y_px.astype(np.float64)
    pc = np.stack([(u - c) / f * depth, -(v - c) / f * depth, -depth], axis=-1)
    T = renderer.T_world_camera(data, cid)
    pw = pc @ T[:3, :3].T + T[:3, 3]
    return np.linalg.norm(pw - np.asarray(point_w, dtype=float), axis=-1) < radius_m


def deformation_signal(
    model: mujoco.MjModel,
    hover: tuple[np.ndarray, np.ndarray],
    pressed: list[tuple[float, np.ndarray, np.ndarray]],
    region: np.ndarray,
    radius_m: float,
) -> DeformationSignal:
    """The signal of each (force_n, image, seg) in `pressed` against `hover` = (image, seg):
    mean |pressed - hover| over `region` pixels that show tissue in both frames."""
    image0, seg0 = hover
    base = region & tissue_mask(model, seg0)
    forces, signals, counts = [], [], []
    for force_n, image, seg in pressed:
        mask = base & tissue_mask(model, seg)
        if not mask.any():
            raise InvalidSimOption("region", "no tissue pixel", "a region that shows tissue")
        diff = np.abs(image.astype(np.float64) - image0.astype(np.float64)).mean(axis=-1)
        forces.append(float(force_n))
        signals.append(float(diff[mask].mean()))
        counts.append(int(mask.sum()))
    return DeformationSignal(tuple(forces), tuple(signals), tuple(counts), float(radius_m))
