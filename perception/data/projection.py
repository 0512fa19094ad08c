"""Where a tool tip lands in a rendered MuJoCo camera image, and whether the camera sees it.

Pixel positions come from the endoscope's lens model (robot.sim.optics.project_point: the
camera looks along its -z, x right, y up; u right, v down, pixel centres at integers, image
centre at (size - 1) / 2; the optics' barrel distortion when the renderer has a lens), so a
label lands where the rendered image shows the point. Used to label dataset frames; the
loop's camera model supplies the same numbers at run time.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from perception.runtime.roi import TipView
from robot.geometry import SIDES

__all__ = [
    "LENS_CLEARANCE_M",
    "TipPixel",
    "TipProjector",
    "capsule_end_w",
    "focal_px",
    "project_point",
    "tip_pixel",
]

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


def _camera_pose(data: mujoco.MjData, camera_id: int) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = data.cam_xmat[camera_id].reshape(3, 3)
    T[:3, 3] = data.cam_xpos[camera_id]
    return T


def project_point(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    camera_id: int,
    point_w: np.ndarray,
    size_px: int,
    distortion_k: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> tuple[float, float, float]:
    """(u, v) [px] and depth along the optical axis [m] of a world point in camera
    `camera_id` (square image, through the lens `distortion_k`).

    Reads `data.cam_xpos`/`cam_xmat`: call after `mj_kinematics` or `mj_camlight` (rendering
    calls it), so randomised camera poses are taken into account.
    """
    from robot.sim.optics import project_point as lens_project

    T = _camera_pose(data, camera_id)
    depth = -float((T[:3, :3].T @ (np.asarray(point_w, np.float64) - T[:3, 3]))[2])
    if depth <= 1e-9:
        return math.nan, math.nan, depth
    fovy = float(model.cam_fovy[camera_id])
    u, v = lens_project(T, fovy, size_px, tuple(distortion_k), np.asarray(point_w, np.float64))
    return float(u), float(v), depth


def focal_px(
    model: mujoco.MjModel,
    camera_id: int,
    size_px: int,
    distortion_k: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> float:
    """The output image's focal length [px] (the lens's, robot.sim.optics)."""
    from robot.sim.optics import opencv_intrinsics

    K, _ = opencv_intrinsics(float(model.cam_fovy[camera_id]), size_px, tuple(distortion_k))
    return float(K[0, 0])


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
    distortion_k: tuple[float, float, float] = (0.0, 0.0, 0.0),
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
    u, v, depth = project_point(model, data, camera_id, point_w, size_px, distortion_k)
    f_px = focal_px(model, camera_id, size_px, distortion_k)
    scale = f_px / depth if depth > 1e-9 else math.nan  # at the centre of the lens
    inside = depth > 0 and -0.5 <= u < size_px - 0.5 and -0.5 <= v < size_px - 0.5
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


class TipProjector:
    """Each instrument tip's `TipView` (pixel through the lens, visibility, image scale) in a
    robot simulation's endoscope image: the one camera model the data set's labels and the
    loop's estimator both use.

    Reads the simulation (robot.sim.simulation.Simulation) at its current state: its
    endoscope camera, tip radius, and the renderer's lens (randomised per sequence). A tool's
    own geoms (shaft, wrist, jaws) never hide its tip; the endoscope's housing hides nothing.
    """

    def __init__(self, sim) -> None:
        self.sim = sim
        m = sim.model
        self.camera_id = m.camera("endoscope").id
        self.tip_radius_m = float(sim.scene.config.tip_radius_m)
        names = [m.body(int(m.geom_bodyid[g])).name for g in range(m.ngeom)]
        lens = [g for g, n in enumerate(names) if n.startswith("camera")]
        self.own_geoms = {
            side: tuple(lens + [g for g, n in enumerate(names) if side in n.split("_")])
            for side in SIDES
        }

    def distortion_k(self) -> tuple[float, float, float]:
        """The renderer's lens (robot.sim.optics), or none."""
        optics = getattr(self.sim.renderer, "optics", None)
        return tuple(optics.distortion_k) if optics is not None else (0.0, 0.0, 0.0)

    def __call__(self, tips_w, size_px: int) -> dict[str, TipView]:
        """Tip world positions [m] by side -> where each is in a `size_px` image."""
        k = self.distortion_k()
        out = {}
        for side, tip_w in tips_w.items():
            px = tip_pixel(
                self.sim.model,
                self.sim.data,
                self.camera_id,
                np.asarray(tip_w, np.float64),
                size_px,
                self.tip_radius_m,
                self.own_geoms[side],
                k,
            )
            out[side] = TipView(px.u_px, px.v_px, px.visible, px.px_per_m)
        return out
