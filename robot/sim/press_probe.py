"""One straight press of a robot-scene instrument into the tissue shell: the force at a depth,
wherever the press is and wherever the shell's fine zone is (the shell is accurate within ~4 mm
of its fine zone; docs/physics.md).

    from robot.sim.press_probe import press_force_n
    press_force_n("left", (-0.022, 0.004), centre_xy_m=(-0.022, 0.004), depth_m=0.004)
"""

from __future__ import annotations

import numpy as np

from robot.errors import InvalidSimOption
from robot.geometry import SIDES, SITE_CENTRE_W_M
from robot.kinematics.model import load_model
from robot.kinematics.rcm_ik import RcmIkSolver
from robot.sim.scene import SceneConfig
from robot.sim.simulation import SimConfig, Simulation

__all__ = ["press_force_n"]

_RAMP_STEPS, _HOLD_STEPS = 200, 100  # 1 s down from 4 mm above, 0.5 s held (5 ms steps)


def press_force_n(
    side: str,
    site_xy_m: tuple[float, float],
    centre_xy_m: tuple[float, float] = (0.0, 0.0),
    depth_m: float = 0.004,
    ik: RcmIkSolver | None = None,
) -> float:
    """Force [N] on instrument `side`'s tip pressed straight down `depth_m` [m] into the shell at
    `site_xy_m` (world x, y [m]), the shell's fine zone centred at `centre_xy_m`; the other tip
    stays at home."""
    if side not in SIDES:
        raise InvalidSimOption("side", side, list(SIDES))
    if not 0.0 < depth_m <= 0.010:
        raise InvalidSimOption("depth_m", depth_m, "in (0, 10] mm")
    ik = ik or RcmIkSolver(load_model())
    cfg = SceneConfig(tissue_centre_w_m=(*centre_xy_m, SITE_CENTRE_W_M[2]))
    touch_z = cfg.tissue_top_z_m + cfg.tip_radius_m
    home = cfg.home
    with Simulation(SimConfig(scene=cfg, render_size_px=64)) as sim:
        for k in range(_RAMP_STEPS + _HOLD_STEPS):
            z = touch_z + 0.004 - (0.004 + depth_m) * min(k / _RAMP_STEPS, 1.0)
            tip = np.array([*site_xy_m, z])
            left, right = (tip, home.tip_right_w) if side == "left" else (home.tip_left_w, tip)
            sim.set_solution(ik.solve(left, right, [0.0, 0.0, -1.0], home.camera_depth_m))
            sim.step()
        return float(sim.contact_force(side).force_n)
