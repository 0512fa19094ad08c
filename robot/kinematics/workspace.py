"""The documented workspace: where both tool tips must reach with the camera looking at it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from robot.errors import InvalidGeometry, TargetOutOfWorkspace

__all__ = ["Workspace", "WorkspaceSamples"]


class WorkspaceSamples(NamedTuple):
    """N random requests drawn from the workspace."""

    tip_left_w: np.ndarray  # (N, 3) [m]
    tip_right_w: np.ndarray  # (N, 3) [m]
    view_dir_w: np.ndarray  # (N, 3) unit
    camera_depth_m: np.ndarray  # (N,)
    view_roll_rad: np.ndarray  # (N,)


@dataclass(frozen=True)
class Workspace:
    """A box around the target site below the incision (world frame, origin at the incision).

    Both instrument tips may be anywhere in the box while the camera views it: view direction
    within `view_cone_half_angle_rad` of straight down (the axis from the incision through the
    site centre), camera tip `camera_depth_*_m` below the incision, view roll in
    +-`view_roll_max_rad`. `handed`: the left tip is drawn in the box's -x half and the right
    tip in its +x half (in the world frame), so the shafts need not cross.
    """

    site_centre_w_m: tuple[float, float, float] = (0.0, 0.0, -0.100)
    box_size_m: tuple[float, float, float] = (0.080, 0.080, 0.060)
    view_cone_half_angle_rad: float = math.radians(15.0)
    camera_depth_min_m: float = 0.020
    camera_depth_max_m: float = 0.040
    view_roll_max_rad: float = math.radians(15.0)
    port_radius_m: float = 0.014
    handed: bool = False

    @classmethod
    def collision_free(cls) -> Workspace:
        """The shaft-collision-free variant: camera tip at the incision plane (it looks
        through the port) and each tip on its own side of the site."""
        return cls(camera_depth_min_m=0.0, camera_depth_max_m=0.0, handed=True)

    def __post_init__(self) -> None:
        if any(not (math.isfinite(s) and s > 0) for s in self.box_size_m):
            raise InvalidGeometry("box_size_m", self.box_size_m, "each side finite and > 0")
        if not 0.0 <= self.view_cone_half_angle_rad < math.pi / 2:
            raise InvalidGeometry(
                "view_cone_half_angle_rad", self.view_cone_half_angle_rad, "must be in [0, pi/2)"
            )
        if not all(math.isfinite(c) for c in self.site_centre_w_m):
            raise InvalidGeometry("site_centre_w_m", self.site_centre_w_m, "must be finite")
        if not 0.0 <= self.view_roll_max_rad <= math.pi:
            raise InvalidGeometry("view_roll_max_rad", self.view_roll_max_rad, "must be in [0, pi]")
        if not 0.0 <= self.camera_depth_min_m <= self.camera_depth_max_m:
            raise InvalidGeometry(
                "camera_depth_min_m",
                self.camera_depth_min_m,
                "need 0 <= camera_depth_min_m <= camera_depth_max_m",
            )
        top = self.site_centre_w_m[2] + self.box_size_m[2] / 2
        if top >= -self.camera_depth_max_m:
            raise InvalidGeometry(
                "box_size_m", self.box_size_m, "the box must lie below the deepest camera tip"
            )
        if not (math.isfinite(self.port_radius_m) and self.port_radius_m > 0):
            raise InvalidGeometry("port_radius_m", self.port_radius_m, "must be > 0")

    def check_target(self, point_w: np.ndarray, name: str = "target") -> None:
        """Raise TargetOutOfWorkspace (with the distance outside the box) if outside."""
        p = np.asarray(point_w, dtype=float)
        half = np.asarray(self.box_size_m) / 2
        outside = np.abs(p - np.asarray(self.site_centre_w_m)) - half
        if (outside > 0).any():
            axis = int(np.argmax(outside))
            raise TargetOutOfWorkspace(
                name,
                p.round(6).tolist(),
                f"{'xyz'[axis]} outside the {self.box_size_m} m box around {self.site_centre_w_m}",
                float(np.linalg.norm(np.maximum(outside, 0.0))),
            )

    def sample(self, rng: np.random.Generator, n: int) -> WorkspaceSamples:
        """n requests: tips uniform in the box, view directions uniform in the cone."""
        centre, half = np.asarray(self.site_centre_w_m), np.asarray(self.box_size_m) / 2
        tips = centre + rng.uniform(-1.0, 1.0, size=(2, n, 3)) * half
        if self.handed:
            tips[0, :, 0] = centre[0] - np.abs(tips[0, :, 0] - centre[0])
            tips[1, :, 0] = centre[0] + np.abs(tips[1, :, 0] - centre[0])
        # Uniform on the spherical cap around -z: cos(theta) uniform in [cos(max), 1].
        cos_t = rng.uniform(math.cos(self.view_cone_half_angle_rad), 1.0, n)
        sin_t = np.sqrt(1.0 - cos_t**2)
        phi = rng.uniform(0.0, 2 * math.pi, n)
        view = np.stack([sin_t * np.cos(phi), sin_t * np.sin(phi), -cos_t], axis=1)
        depth = rng.uniform(self.camera_depth_min_m, self.camera_depth_max_m, n)
        roll = rng.uniform(-self.view_roll_max_rad, self.view_roll_max_rad, n)
        return WorkspaceSamples(tips[0], tips[1], view, depth, roll)
