"""Where a tool tip lands in a rendered MuJoCo camera image, and whether the camera sees it.

Pinhole model of a MuJoCo camera (no lens distortion): the camera looks along its -z axis, x
to the right, y up; `fovy` is the vertical field of view. Pixel coordinates: u to the right
of the image's left edge, v below its top edge [px], (W/2, H/2) on the optical axis, as
`mujoco.Renderer` returns images (row 0 at the top). Used to label dataset frames; the
loop's camera model supplies the same numbers at run time.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

__all__ = ["LENS_CLEARANCE_M", "TipPixel", "capsule_end_w", "project_point", "tip_pixel"]

LENS_CLEARANCE_M = 0.002
"""Visibility rays start this far in front of the lens (clear of the endoscope's own tip)."""


class TipPixel(NamedTuple):
    """A point's pixel position [px], its depth in front of the lens [m] and visibility."""

    u_px: float
    v_px: float
    depth_m: float
    """Distance along the optical axis (> 0: in front of the camera) [m]."""
    px_per_m: float
    """Image scale at that depth: focal length [px] / depth [m] (nan behind the lens)."""
    in_image: bool
    visible: bool
    """In the image, in front of the lens and not hidden behind another geom."""


def project_point(
    model: mujoco.MjModel, data: mujoco.MjData, camera_id: int, point_w: np.ndarray, size_px: int
) -> tuple[float, float, float]:
    """(u, v) [px] and depth [m] of a world point in camera `camera_id` (square image).

    Reads `data.cam_xpos`/`cam_xmat`: call after `mj_kinematics` or `mj_camlight` (rendering
    calls it), so randomised camera poses are taken into account.
    """
    rot = data.cam_xmat[camera_id].reshape(3, 3)
    pc = rot.T @ (np.asarray(point_w, np.float64) - data.cam_xpos[camera_id])
    depth = -float(pc[2])
    f_px = 0.5 * size_px / math.tan(math.radians(float(model.cam_fovy[camera_id])) / 2.0)
    if depth <= 1e-9:
        return math.nan, math.nan, depth
    return 0.5 * size_px + f_px * pc[0] / depth, 0.5 * size_px - f_px * pc[1] / depth, depth


def capsule_end_w(data: mujoco.MjData, geom_id: int, model: mujoco.MjModel) -> np.ndarray:
    """World position [m] of the centre of a capsule's lowest end sphere (world z): the tip
    of a tool that points down at the tissue."""
    axis = data.geom_xmat[geom_id].reshape(3, 3)[:, 2]
    half = float(model.geom_size[geom_id, 1]) * axis
    a, b = data.geom_xpos[geom_id] - half, data.geom_xpos[geom_id] + half
    return (a if a[2] <= b[2] else b).copy()


def tip_pixel(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    camera_id: int,
    point_w: np.ndarray,
    size_px: int,
    radius_m: float = 0.0,
    own_geoms: tuple[int, ...] | list[int] = (),
) -> TipPixel:
    """Projection and visibility of a tip (a sphere of `radius_m` [m] about `point_w`).

    Visible: projected inside the image, in front of the lens, and the ray from the lens to
    the tip meets no geom before the tip's sphere other than the tool's own (`own_geoms`: its
    shaft, wrist, jaws; seen down the shaft from beside the incision, the shaft's end always
    covers the tip's centre, and the dent around it stays in view). The other instrument or
    the robot in front of it hides it. Rays start `LENS_CLEARANCE_M` ahead of the lens and
    meet the geom groups the renderer shows (0-2). Flex tissue is not ray-cast: a tip
    pressing into the surface stays visible, as from above.
    """
    u, v, depth = project_point(model, data, camera_id, point_w, size_px)
    f_px = 0.5 * size_px / math.tan(math.radians(float(model.cam_fovy[camera_id])) / 2.0)
    scale = f_px / depth if depth > 1e-9 else math.nan
    inside = depth > 0 and 0.0 <= u < size_px and 0.0 <= v < size_px
    if not inside:
        return TipPixel(u, v, depth, scale, False, False)
    point = np.asarray(point_w, np.float64)
    lens = data.cam_xpos[camera_id].copy()
    unit = (point - lens) / np.linalg.norm(point - lens)
    origin = lens + LENS_CLEARANCE_M * unit
    reach = float(np.linalg.norm(point - origin)) - radius_m - 1e-4
    own = {int(g) for g in own_geoms}
    groups = np.array([1, 1, 1, 0, 0, 0], np.uint8)
    geom = np.array([-1], np.int32)
    travelled, visible = 0.0, True
    for _ in range(32):  # step past the tool's own geoms, one hit at a time
        hit = mujoco.mj_ray(model, data, origin + travelled * unit, unit, groups, 1, -1, geom)
        if hit < 0 or travelled + hit >= reach:
            break
        if int(geom[0]) not in own:
            visible = False
            break
        travelled += hit + 1e-5
    return TipPixel(u, v, depth, scale, True, bool(visible))
