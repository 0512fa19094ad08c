"""Shaft-to-shaft clearance inside the patient (below the incision), from FK.

The IK does not forbid shafts from crossing: with the RCMs 8 mm either side of a 10 mm
endoscope, an instrument aimed across the camera axis meets the camera shaft below the port.
These figures make that visible (`silsim rcm-check` reports them, as information).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from robot.kinematics.frames import frame_poses
from robot.kinematics.model import RobotModel

__all__ = ["ShaftClearance", "segment_distance", "shaft_clearance"]


class ShaftClearance(NamedTuple):
    """Surface-to-surface gaps between shaft segments below the incision [m]; < 0 = overlap."""

    camera_left_m: float
    camera_right_m: float
    left_right_m: float

    @property
    def min_m(self) -> float:
        return min(self.camera_left_m, self.camera_right_m, self.left_right_m)


def segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> float:
    """Shortest distance between segments p1-q1 and p2-q2 [m] (Ericson, Real-Time Collision
    Detection, 5.1.9), degenerate segments included."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = float(d1 @ d1), float(d2 @ d2), float(d2 @ r)
    eps = 1e-18
    if a <= eps and e <= eps:
        return float(np.linalg.norm(r))
    if a <= eps:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = float(d1 @ r)
        if e <= eps:
            s, t = min(max(-c / a, 0.0), 1.0), 0.0
        else:
            b = float(d1 @ d2)
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(max(-c / a, 0.0), 1.0), 0.0
            elif t > 1.0:
                s, t = min(max((b - c) / a, 0.0), 1.0), 1.0
    return float(np.linalg.norm((p1 + s * d1) - (p2 + t * d2)))


def shaft_clearance(
    robot: RobotModel,
    q: np.ndarray,
    *,
    camera_radius_m: float = 0.005,
    instrument_radius_m: float = 0.0025,
    incision_w: np.ndarray | None = None,
) -> ShaftClearance:
    """Gaps between the endoscope (incision -> camera tip) and the instrument shafts (RCM ->
    jaw hinge) at q, minus the shaft radii [m]."""
    incision = np.zeros(3) if incision_w is None else np.asarray(incision_w, dtype=float)
    poses = frame_poses(robot, q, ("camera", "rcm_left", "shaft_left", "rcm_right", "shaft_right"))
    cam_tip = poses["camera"][:3, 3]
    seg = {s: (poses[f"rcm_{s}"][:3, 3], poses[f"shaft_{s}"][:3, 3]) for s in ("left", "right")}
    cam_r, ins_r = camera_radius_m, instrument_radius_m
    return ShaftClearance(
        segment_distance(incision, cam_tip, *seg["left"]) - cam_r - ins_r,
        segment_distance(incision, cam_tip, *seg["right"]) - cam_r - ins_r,
        segment_distance(*seg["left"], *seg["right"]) - 2 * ins_r,
    )
