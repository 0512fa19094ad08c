"""What the mapping asks of the robot: tool-tip and camera targets (world frame, SI units)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["SlaveTargets", "lerp_targets"]

Vec3 = tuple[float, float, float]


class SlaveTargets(NamedTuple):
    """Tip positions [m], camera view direction (unit) and roll about it [rad], camera depth
    below the incision [m], instrument roll and jaw opening per side (left, right) [rad]."""

    tip_left_w: Vec3
    tip_right_w: Vec3
    view_dir_w: Vec3
    view_roll_rad: float
    camera_depth_m: float
    roll_rad: tuple[float, float]
    jaw_rad: tuple[float, float]

    def tip(self, side: str) -> np.ndarray:
        return np.array(self.tip_left_w if side == "left" else self.tip_right_w)


def _v(a: np.ndarray) -> Vec3:
    return (float(a[0]), float(a[1]), float(a[2]))


def lerp_targets(a: SlaveTargets, b: SlaveTargets, s: float) -> SlaveTargets:
    """The targets a fraction s in [0, 1] of the way from a to b (the view direction is
    interpolated and renormalised)."""

    def mix(x, y):
        return (1.0 - s) * np.asarray(x, dtype=float) + s * np.asarray(y, dtype=float)

    view = mix(a.view_dir_w, b.view_dir_w)
    n = float(np.linalg.norm(view))
    view = view / n if n > 1e-12 else np.asarray(b.view_dir_w)
    roll = mix(a.roll_rad, b.roll_rad)
    jaw = mix(a.jaw_rad, b.jaw_rad)
    return SlaveTargets(
        _v(mix(a.tip_left_w, b.tip_left_w)),
        _v(mix(a.tip_right_w, b.tip_right_w)),
        _v(view),
        float((1.0 - s) * a.view_roll_rad + s * b.view_roll_rad),
        float((1.0 - s) * a.camera_depth_m + s * b.camera_depth_m),
        (float(roll[0]), float(roll[1])),
        (float(jaw[0]), float(jaw[1])),
    )


def rotation_from_axis_angle(w: np.ndarray) -> np.ndarray:
    """Rodrigues: the rotation by |w| [rad] about w."""
    theta = float(np.linalg.norm(w))
    if theta < 1e-12:
        return np.eye(3)
    k = w / theta
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(theta) * K + (1.0 - math.cos(theta)) * (K @ K)
