"""A scripted motion of the whole robot: the camera view wobbles, the left tool circles above
the tissue, the right tool presses the tissue's fine zone (raised-cosine depth, never a step).

Used by the simulation tests and `silsim bench sim`; targets come from the RCM IK.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot.errors import InvalidSimOption
from robot.geometry import CAMERA_DEPTH_NOMINAL_M, GEOMETRY, SITE_CENTRE_W_M
from robot.kinematics.rcm_ik import RcmIkSolver, RcmSolution
from robot.sim.scene import SceneConfig

__all__ = ["PressAndWobble"]

_X, _Y, _Z = SITE_CENTRE_W_M
_TISSUE_TOP_Z_M = SceneConfig().tissue_top_z_m  # the default scene's tissue surface at rest


@dataclass(frozen=True)
class PressAndWobble:
    """Targets over time (SI units). The right tip's depth below the touching point goes from
    -`press_start_m` (above) to `press_depth_m` and back with period `press_period_s`. The
    defaults keep both tips in the documented workspace (`Workspace`: the left tip >= 20 mm
    left of the right one, their depths within 20 mm)."""

    tissue_top_z_m: float = _TISSUE_TOP_Z_M
    tip_radius_m: float = GEOMETRY.instrument_shaft_radius_m
    press_depth_m: float = 0.007
    press_start_m: float = 0.002
    press_period_s: float = 6.0
    press_xy_m: tuple[float, float] = (0.003, -0.003)
    left_centre_w_m: tuple[float, float, float] = (_X - 0.022, _Y + 0.004, _TISSUE_TOP_Z_M + 0.012)
    left_radius_m: float = 0.006
    left_period_s: float = 3.0
    view_wobble_rad: float = math.radians(4.0)
    view_period_s: float = 4.0
    camera_depth_m: float = CAMERA_DEPTH_NOMINAL_M

    def __post_init__(self) -> None:
        amplitude = self.press_depth_m + self.press_start_m
        peak_speed = math.pi * amplitude / self.press_period_s
        if not 0 < peak_speed <= 0.005:
            raise InvalidSimOption(
                "press_period_s",
                self.press_period_s,
                f"long enough for a peak press speed <= 5 mm/s (now {peak_speed * 1e3:.2f} mm/s)",
            )
        if not 0 <= self.press_depth_m <= 0.010:
            raise InvalidSimOption("press_depth_m", self.press_depth_m, "in [0, 10] mm")

    def depth_m(self, t_s: float) -> float:
        """Right tip depth below the touching point at time t [m] (< 0: above the tissue)."""
        amplitude = self.press_depth_m + self.press_start_m
        return (
            -self.press_start_m
            + amplitude * (1 - math.cos(2 * math.pi * t_s / self.press_period_s)) / 2
        )

    def targets(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(tip_left_w, tip_right_w, view_dir_w) at time t."""
        a = 2 * math.pi * t_s / self.left_period_s
        cl = np.asarray(self.left_centre_w_m)
        left = cl + self.left_radius_m * np.array([math.cos(a) - 1.0, math.sin(a), 0.0])
        z = self.tissue_top_z_m + self.tip_radius_m - self.depth_m(t_s)
        right = np.array([self.press_xy_m[0], self.press_xy_m[1], z])
        b = 2 * math.pi * t_s / self.view_period_s
        w = self.view_wobble_rad * math.sin(b)  # tilt about x, then y, smoothly from 0
        view = np.array([math.sin(w) * math.cos(b), math.sin(w) * math.sin(b), -math.cos(w)])
        return left, right, view

    def solve(self, ik: RcmIkSolver, t_s: float) -> RcmSolution:
        """The RCM IK solution for time t."""
        left, right, view = self.targets(t_s)
        return ik.solve(left, right, view, camera_depth_m=self.camera_depth_m)
