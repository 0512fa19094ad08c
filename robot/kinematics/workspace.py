"""The documented workspace: where both tool tips reach, in the camera's view, with no two
shafts closer than the clearance bound (`silsim rcm-check` verifies all three).

A request is both tip targets (world), a view direction within a cone around the site axis, a
camera depth and a view roll. The tips may be anywhere in the box, as a pair that keeps the
bimanual working posture: seen from the camera, the left tip is at least
`tip_separation_min_m` left of the right tip (image x, the platform's x axis) and their depths
along the optical axis differ by at most `tip_depth_difference_max_m`. With the box
`tip_separation_min_m` wider than 60 mm, each tip alone sweeps >= 60 x 60 x 40 mm of it.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from robot.errors import InvalidGeometry, TargetOutOfWorkspace
from robot.geometry import CAMERA_DEPTH_RANGE_M, GEOMETRY, SITE_CENTRE_W_M
from robot.kinematics.view import view_rotations

__all__ = ["Workspace", "WorkspaceSamples"]


class WorkspaceSamples(NamedTuple):
    """N requests drawn from the workspace."""

    tip_left_w: np.ndarray  # (N, 3) [m]
    tip_right_w: np.ndarray  # (N, 3) [m]
    view_dir_w: np.ndarray  # (N, 3) unit
    camera_depth_m: np.ndarray  # (N,)
    view_roll_rad: np.ndarray  # (N,)

    def __len__(self) -> int:  # type: ignore[override]
        return len(self.camera_depth_m)

    def concat(self, other: WorkspaceSamples) -> WorkspaceSamples:
        """These requests followed by `other`'s."""
        return WorkspaceSamples(
            *(np.concatenate([a, b]) for a, b in zip(tuple(self), tuple(other), strict=True))
        )


@dataclass(frozen=True)
class Workspace:
    """A box around the target site below the incision (world frame, origin at the incision).

    Both instrument tips anywhere in the box, as a pair (the module docstring), while the
    camera views it: view direction within `view_cone_half_angle_rad` of straight down (the
    axis from the incision through the site centre), camera tip `camera_depth_*_m` below the
    incision, view roll in +-`view_roll_max_rad`. `handed` (a stricter variant): also the left
    tip in the box's -x half and the right tip in its +x half (world x).
    """

    site_centre_w_m: tuple[float, float, float] = SITE_CENTRE_W_M
    box_size_m: tuple[float, float, float] = (0.080, 0.060, 0.040)
    view_cone_half_angle_rad: float = math.radians(15.0)
    camera_depth_min_m: float = CAMERA_DEPTH_RANGE_M[0]
    camera_depth_max_m: float = CAMERA_DEPTH_RANGE_M[1]
    view_roll_max_rad: float = math.radians(15.0)
    tip_separation_min_m: float = 0.020
    tip_depth_difference_max_m: float = 0.020
    port_radius_m: float = GEOMETRY.port_radius_m
    handed: bool = False

    @classmethod
    def collision_free(cls) -> Workspace:
        """The stricter handed variant (each tip in its own half of the box). The default
        workspace is collision-free too; this one is kept for comparison."""
        return cls(handed=True)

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
        if not 0.0 <= self.tip_separation_min_m < self.box_size_m[0]:
            raise InvalidGeometry(
                "tip_separation_min_m",
                self.tip_separation_min_m,
                f"must be in [0, box x side = {self.box_size_m[0]}) m",
            )
        if not (math.isfinite(self.port_radius_m) and self.port_radius_m > 0):
            raise InvalidGeometry("port_radius_m", self.port_radius_m, "must be > 0")
        if not 0.0 <= self.tip_depth_difference_max_m:
            raise InvalidGeometry(
                "tip_depth_difference_max_m", self.tip_depth_difference_max_m, "must be >= 0"
            )

    # -- membership ---------------------------------------------------------------------------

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

    def pair_gaps(
        self,
        tip_left_w: np.ndarray,
        tip_right_w: np.ndarray,
        view_dir_w: np.ndarray,
        view_roll_rad: np.ndarray | float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(image-x separation right - left, |depth difference| along the optical axis) [m],
        per request ((N, 3) or (3,) inputs)."""
        left = np.atleast_2d(np.asarray(tip_left_w, dtype=float))
        right = np.atleast_2d(np.asarray(tip_right_w, dtype=float))
        R = view_rotations(np.atleast_2d(view_dir_w), np.atleast_1d(view_roll_rad))
        d = np.einsum("nij,ni->nj", R, right - left)  # (right - left) in the camera axes
        return d[:, 0], np.abs(d[:, 2])

    def check_pair(
        self,
        tip_left_w: np.ndarray,
        tip_right_w: np.ndarray,
        view_dir_w: np.ndarray,
        view_roll_rad: float = 0.0,
    ) -> None:
        """Raise TargetOutOfWorkspace if a tip is outside the box or the pair breaks the
        working posture (separation in the image, depth difference)."""
        self.check_target(tip_left_w, "tip_left_w")
        self.check_target(tip_right_w, "tip_right_w")
        sep, dz = self.pair_gaps(tip_left_w, tip_right_w, view_dir_w, view_roll_rad)
        if sep[0] < self.tip_separation_min_m:
            raise TargetOutOfWorkspace(
                "tip_right_w - tip_left_w",
                round(float(sep[0]), 6),
                f"the left tip must be >= {self.tip_separation_min_m} m left of the right tip "
                "in the image (camera x)",
                self.tip_separation_min_m - float(sep[0]),
            )
        if dz[0] > self.tip_depth_difference_max_m:
            raise TargetOutOfWorkspace(
                "tip depth difference",
                round(float(dz[0]), 6),
                f"the tips' depths along the optical axis may differ by <= "
                f"{self.tip_depth_difference_max_m} m",
                float(dz[0]) - self.tip_depth_difference_max_m,
            )

    def _keep(self, left: np.ndarray, right: np.ndarray, view: np.ndarray, roll: np.ndarray):
        sep, dz = self.pair_gaps(left, right, view, roll)
        keep = (sep >= self.tip_separation_min_m) & (dz <= self.tip_depth_difference_max_m)
        if self.handed:
            c = self.site_centre_w_m[0]
            keep &= (left[:, 0] <= c) & (right[:, 0] >= c)
        return keep

    # -- sampling -----------------------------------------------------------------------------

    def _views(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        # Uniform on the spherical cap around -z: cos(theta) uniform in [cos(max), 1].
        cos_t = rng.uniform(math.cos(self.view_cone_half_angle_rad), 1.0, n)
        sin_t = np.sqrt(1.0 - cos_t**2)
        phi = rng.uniform(0.0, 2 * math.pi, n)
        view = np.stack([sin_t * np.cos(phi), sin_t * np.sin(phi), -cos_t], axis=1)
        roll = rng.uniform(-self.view_roll_max_rad, self.view_roll_max_rad, n)
        return view, roll

    def sample(self, rng: np.random.Generator, n: int) -> WorkspaceSamples:
        """n requests: views uniform in the cone, rolls and depths uniform, tips uniform in the
        box; pairs that break the working posture are drawn again (with the two tips swapped
        first when that is all it takes)."""
        centre, half = np.asarray(self.site_centre_w_m), np.asarray(self.box_size_m) / 2
        parts, have = [], 0
        while have < n:
            m = 4 * (n - have) + 16
            view, roll = self._views(rng, m)
            a = centre + rng.uniform(-1.0, 1.0, size=(m, 3)) * half
            b = centre + rng.uniform(-1.0, 1.0, size=(m, 3)) * half
            sep, _ = self.pair_gaps(a, b, view, roll)
            swap = sep < 0
            a[swap], b[swap] = b[swap].copy(), a[swap].copy()
            keep = self._keep(a, b, view, roll)
            depth = rng.uniform(self.camera_depth_min_m, self.camera_depth_max_m, m)
            parts.append(WorkspaceSamples(a[keep], b[keep], view[keep], depth[keep], roll[keep]))
            have += int(keep.sum())
        out = parts[0]
        for p in parts[1:]:
            out = out.concat(p)
        return WorkspaceSamples(*(x[:n] for x in out))

    def boundary_points_w(self) -> np.ndarray:
        """The box's 8 corners and 12 edge midpoints (20, 3) [m]."""
        centre, half = np.asarray(self.site_centre_w_m), np.asarray(self.box_size_m) / 2
        pts = [c for c in itertools.product((-1.0, 0.0, 1.0), repeat=3) if sum(map(abs, c)) >= 2]
        return centre + np.array(pts) * half

    def boundary_views(self, azimuths: int = 8) -> tuple[np.ndarray, np.ndarray]:
        """View directions on the cone's edge at `azimuths` even steps, each with both extreme
        rolls: ((2 * azimuths, 3), (2 * azimuths,))."""
        a = self.view_cone_half_angle_rad
        phi = np.repeat(np.linspace(0.0, 2 * math.pi, azimuths, endpoint=False), 2)
        view = np.stack(
            [
                math.sin(a) * np.cos(phi),
                math.sin(a) * np.sin(phi),
                -math.cos(a) * np.ones_like(phi),
            ],
            axis=1,
        )
        roll = np.tile([-self.view_roll_max_rad, self.view_roll_max_rad], azimuths)
        return view, roll

    def boundary(self) -> WorkspaceSamples:
        """Explicit samples of the workspace's edges: every pair of box corners and edge
        midpoints (one per tip) that keeps the working posture, seen from every extreme view
        (the cone's edge at 8 azimuths x both extreme rolls), at both extreme camera depths."""
        pts = self.boundary_points_w()
        view, roll = self.boundary_views()
        i, j, k = np.meshgrid(
            np.arange(len(pts)), np.arange(len(pts)), np.arange(len(view)), indexing="ij"
        )
        i, j, k = i.ravel(), j.ravel(), k.ravel()
        keep = self._keep(pts[i], pts[j], view[k], roll[k])
        i, j, k = i[keep], j[keep], k[keep]
        depths = np.array([self.camera_depth_min_m, self.camera_depth_max_m])
        n = len(i)
        return WorkspaceSamples(
            np.tile(pts[i], (2, 1)),
            np.tile(pts[j], (2, 1)),
            np.tile(view[k], (2, 1)),
            np.repeat(depths, n),
            np.tile(roll[k], 2),
        )
