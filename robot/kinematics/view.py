"""The endoscope's view: its orientation from a view direction and roll, and what it sees.

The camera frame is the platform's orientation (optical axis -z, image right +x, image up +y,
the MuJoCo camera convention) at the endoscope tip; the image is square with a vertical (and
horizontal) field of view `ParaSilsrobGeometry.camera_fovy_deg`.
"""

from __future__ import annotations

import math

import numpy as np

from robot.geometry import GEOMETRY

__all__ = ["in_view", "view_rotations"]


def view_rotations(view_dir_w: np.ndarray, view_roll_rad: np.ndarray) -> np.ndarray:
    """R_world_camera (N, 3, 3) for view directions (N, 3) (need not be unit; must point
    into the patient, world z < 0) and rolls (N,) [rad]: the minimal rotation taking world z to
    -view (Rodrigues), then the roll about the optical axis. The RCM IK's platform orientation
    (`RcmIkSolver.platform_pose`) is the same rotation."""
    d = np.atleast_2d(np.asarray(view_dir_w, dtype=float))
    z = -d / np.linalg.norm(d, axis=1, keepdims=True)
    zx, zy, zz = z[:, 0], z[:, 1], z[:, 2]
    k = 1.0 / (1.0 + zz)
    x0 = np.stack([1.0 - k * zx * zx, -k * zx * zy, -zx], axis=1)
    y0 = np.stack([-k * zx * zy, 1.0 - k * zy * zy, -zy], axis=1)
    roll = np.broadcast_to(np.asarray(view_roll_rad, dtype=float), zz.shape)
    c, s = np.cos(roll)[:, None], np.sin(roll)[:, None]
    return np.stack([c * x0 + s * y0, -s * x0 + c * y0, z], axis=2)


def in_view(
    points_camera: np.ndarray,
    radius_m: float = 0.0,
    fovy_deg: float = GEOMETRY.camera_fovy_deg,
    near_m: float = 0.002,
) -> np.ndarray:
    """Whether each point (N, 3), in the camera frame [m], lies in the square view with a ball
    of `radius_m` around it inside the frustum's four side planes, and at least `near_m` in
    front of the lens."""
    p = np.atleast_2d(np.asarray(points_camera, dtype=float))
    depth = -p[:, 2]
    t = math.tan(math.radians(fovy_deg) / 2.0)
    scale = 1.0 / math.sqrt(1.0 + t * t)  # distance to a side plane per unit of (t z - |x|)
    dx = (t * depth - np.abs(p[:, 0])) * scale
    dy = (t * depth - np.abs(p[:, 1])) * scale
    return (depth >= near_m) & (dx >= radius_m) & (dy >= radius_m)
