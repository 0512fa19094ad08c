"""Print (JSON) the force of a straight press at 2, 4 and 6 mm: the right instrument at its
start, the left at its start with the shell's fine zone at the site or under it, and the
bimanual scenario's left site (docs/physics.md, "Off the fine zone"). ~12 s.

    python examples/fine_zone_press.py
"""

from __future__ import annotations

import json

import robot  # noqa: F401  (sets MUJOCO_GL=egl before mujoco loads)
from robot.kinematics.model import load_model
from robot.kinematics.rcm_ik import RcmIkSolver
from robot.sim.press_probe import press_force_n

CASES = {
    "right at (3, -3) mm, fine zone at the site": ("right", (0.003, -0.003), (0.0, 0.0)),
    "left at (-22, 4) mm, fine zone at the site": ("left", (-0.022, 0.004), (0.0, 0.0)),
    "left at (-22, 4) mm, fine zone under it": ("left", (-0.022, 0.004), (-0.022, 0.004)),
    "left at (-10.5, 0) mm (bimanual), fine zone at the site": ("left", (-0.0105, 0.0), (0.0, 0.0)),
}


def main() -> None:
    ik = RcmIkSolver(load_model())
    out = {
        name: [round(press_force_n(s, site, centre, d / 1e3, ik), 3) for d in (2, 4, 6)]
        for name, (s, site, centre) in CASES.items()
    }
    print(json.dumps({"depth_mm": [2, 4, 6], "force_n": out}, indent=1))


if __name__ == "__main__":
    main()
