"""Workspace, tissue-floor, joint-limit and collision clamping: a request in, a safe solve out.

The loop never fails on a target the robot cannot or must not reach. Each tick's request
(teleop.mapping) goes through, in order:

1. the workspace box (robot.kinematics.workspace.Workspace): each tip clipped into it;
2. the tissue floor, a virtual fixture of the simulator: a tip centre no deeper than
   `max_indentation_m` below the touching height over the shell (12 mm, ~7 N, below the
   simulator's 25 N force limit) and not below it over the rigid wall around the shell;
3. the view cone (within `view_cone_half_angle_rad` of straight down), view roll and camera
   depth ranges of the workspace;
4. the RCM IK and shaft clearance: if the IK fails (a joint limit, the reach) or the shafts
   would come closer than `collision_margin_m` (and closer than they are now), the request
   is bisected back toward the last accepted targets and the farthest safe fraction is
   taken (`bisect_steps` halvings). Shaft clearance is robot.kinematics.clearance's, over
   the full shafts. A start pose whose shafts already overlap is accepted with a
   `start_collision:<pair>` event, and the overlap is never allowed to grow from there.

Each clamp that acts records one event line ("workspace:left", "floor:right",
"joint_limit:pitch_left", "collision:camera_right:-0.31mm", ...) that the trace keeps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from robot.errors import RobotError, ShaftCollision
from robot.kinematics.clearance import shaft_clearance
from robot.kinematics.model import RobotModel
from robot.kinematics.rcm_ik import RcmIkSolver, RcmSolution
from robot.kinematics.workspace import Workspace
from teleop.errors import ConfigError
from teleop.targets import SlaveTargets, lerp_targets

__all__ = ["ClampConfig", "ClampResult", "SafeSolver"]


@dataclass(frozen=True)
class ClampConfig:
    """Clamp parameters [m, rad]: the tissue's top surface height and half width (the
    shell's; the wall continues beyond it), the tip sphere radius, the floor, the margin."""

    tissue_top_z_m: float = -0.124
    tissue_centre_xy_m: tuple[float, float] = (0.0, 0.0)
    tissue_half_width_m: float = 0.030
    tip_radius_m: float = 0.0025
    max_indentation_m: float = 0.012
    collision_margin_m: float = 0.0
    bisect_steps: int = 8

    def __post_init__(self) -> None:
        if not 0.0 < self.max_indentation_m <= 0.015:
            raise ConfigError("max_indentation_m", self.max_indentation_m, "in (0, 15] mm")
        if not (math.isfinite(self.collision_margin_m) and 0 <= self.collision_margin_m < 0.01):
            raise ConfigError("collision_margin_m", self.collision_margin_m, "in [0, 10) mm")
        if not 1 <= self.bisect_steps <= 30:
            raise ConfigError("bisect_steps", self.bisect_steps, "an int in [1, 30]")


class ClampResult(NamedTuple):
    """The accepted targets, their IK solution, the smallest shaft clearance there [m], the
    clamp events, and the clearance of each shaft pair [m] (robot.kinematics.clearance's
    order)."""

    targets: SlaveTargets
    solution: RcmSolution
    clearance_min_m: float
    events: list[str]
    gaps_m: tuple[float, ...] = ()


class _Rejected(NamedTuple):
    reason: str


class SafeSolver:
    """Clamps requests and solves them (see the module docstring)."""

    def __init__(
        self,
        robot: RobotModel,
        ik: RcmIkSolver,
        workspace: Workspace | None = None,
        config: ClampConfig | None = None,
    ) -> None:
        self.robot, self.ik = robot, ik
        self.workspace = workspace or Workspace()
        self.config = config or ClampConfig()
        self.last: ClampResult | None = None

    # -- the geometric clamps (pure) --------------------------------------------------------
    def floor_z_m(self, x_m: float, y_m: float) -> float:
        """Lowest tip-centre height at (x, y) [m] (law 2)."""
        c = self.config
        touch = c.tissue_top_z_m + c.tip_radius_m
        over = max(abs(x_m - c.tissue_centre_xy_m[0]), abs(y_m - c.tissue_centre_xy_m[1]))
        return touch - c.max_indentation_m if over <= c.tissue_half_width_m else touch

    def clamp_geometry(self, req: SlaveTargets) -> tuple[SlaveTargets, list[str]]:
        """Laws 1-3 on a request: the clamped request and one event per clamp that acted."""
        ws, events = self.workspace, []
        centre, half = np.asarray(ws.site_centre_w_m), np.asarray(ws.box_size_m) / 2
        tips = []
        for side, tip in (("left", req.tip_left_w), ("right", req.tip_right_w)):
            p = np.clip(np.asarray(tip, dtype=float), centre - half, centre + half)
            if not np.array_equal(p, tip):
                events.append(f"workspace:{side}")
            floor = self.floor_z_m(p[0], p[1])
            if p[2] < floor:
                p[2] = floor
                events.append(f"floor:{side}")
            tips.append(tuple(float(x) for x in p))
        view = np.asarray(req.view_dir_w, dtype=float)
        view = view / np.linalg.norm(view)
        axis = centre / np.linalg.norm(centre)
        cos_max = math.cos(ws.view_cone_half_angle_rad)
        if float(view @ axis) < cos_max - 1e-12:
            perp = view - (view @ axis) * axis
            n = float(np.linalg.norm(perp))
            perp = perp / n if n > 1e-12 else np.zeros(3)
            view = cos_max * axis + math.sin(ws.view_cone_half_angle_rad) * perp
            events.append("view_cone")
        roll = req.view_roll_rad
        if abs(roll) > ws.view_roll_max_rad:
            roll = math.copysign(ws.view_roll_max_rad, roll)
            events.append("view_roll")
        depth = min(max(req.camera_depth_m, ws.camera_depth_min_m), ws.camera_depth_max_m)
        if depth != req.camera_depth_m:
            events.append("camera_depth")
        out = req._replace(
            tip_left_w=tips[0],
            tip_right_w=tips[1],
            view_dir_w=tuple(float(x) for x in view),
            view_roll_rad=float(roll),
            camera_depth_m=float(depth),
        )
        return out, events

    # -- IK and collisions ------------------------------------------------------------------
    def _try(self, t: SlaveTargets, check_collision: bool = True) -> ClampResult | _Rejected:
        try:
            sol = self.ik.solve(
                np.asarray(t.tip_left_w),
                np.asarray(t.tip_right_w),
                np.asarray(t.view_dir_w),
                camera_depth_m=t.camera_depth_m,
                view_roll_rad=t.view_roll_rad,
                roll_rad=t.roll_rad,
                jaw_rad=t.jaw_rad,
            )
        except ShaftCollision as exc:  # the IK's own collision check
            return _Rejected(f"collision:{exc.pair}:{exc.distance_m * 1e3:.2f}mm")
        except RobotError as exc:
            joint = getattr(exc, "joint", None)
            return _Rejected(f"joint_limit:{joint}" if joint else f"reach:{type(exc).__name__}")
        gaps = shaft_clearance(self.robot, sol.q)
        gap = float(gaps.min_m)
        margin = self.config.collision_margin_m
        if check_collision:
            before = None if self.last is None else self.last.gaps_m
            for k, (name, g) in enumerate(zip(gaps._fields, gaps, strict=True)):
                # a pair too close may not come closer (per pair, so one overlap left from
                # the start does not hide another pair closing in)
                if g < margin and (before is None or g < before[k] - 1e-9):
                    return _Rejected(f"collision:{name.removesuffix('_m')}:{g * 1e3:.2f}mm")
        return ClampResult(t, sol, gap, [], tuple(float(g) for g in gaps))

    def solve(self, request: SlaveTargets) -> ClampResult:
        """Clamp and solve one request; the first call must succeed without bisection (the
        start pose), later ones fall back toward the last accepted targets."""
        req, events = self.clamp_geometry(request)
        if self.last is not None and req == self.last.targets:
            # a held request (hands still): the same solve again, without recomputing it
            res = self.last._replace(targets=req, events=events)
            self.last = res
            return res
        res = self._try(req)
        if isinstance(res, _Rejected) and self.last is None:
            if not res.reason.startswith("collision:"):
                raise ConfigError("start pose", request, f"a reachable pose ({res.reason})")
            # the geometry puts the start in contact: accept it, record it, and from here
            # on never let the overlap grow
            events.append(f"start_{res.reason}")
            res = self._try(req, check_collision=False)
        if isinstance(res, _Rejected):
            events.append(res.reason)
            lo, best = 0.0, self.last
            hi = 1.0
            for _ in range(self.config.bisect_steps):
                mid = 0.5 * (lo + hi)
                cand = self._try(lerp_targets(self.last.targets, req, mid))
                if isinstance(cand, _Rejected):
                    hi = mid
                else:
                    lo, best = mid, cand
            res = best
        res = res._replace(events=events)
        self.last = res
        return res
