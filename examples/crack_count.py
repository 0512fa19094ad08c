"""Cracks in the tissue surface: background pixels inside the tissue's projected outline.

Runs the scripted press-and-wobble motion (the right tool pressing up to ~3.2 N, the view
wobbling 4 deg) and, every `--every` seconds, renders the state in each look at each size
and counts the pixels where nothing was drawn (segmentation) inside the outline of the
tissue surface (eroded by 2 px). The watertight skin should give 0 everywhere.

python examples/crack_count.py --json
"""

from __future__ import annotations

import argparse
import json
import sys

import robot  # noqa: F401  (sets MUJOCO_GL=egl before mujoco loads)

LOOKS = ("reference", "endoscope")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="128,384,640", help="image sizes [px]")
    parser.add_argument("--seconds", type=float, default=6.0, help="script time [s]")
    parser.add_argument("--every", type=float, default=0.25, help="frame spacing [s]")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    try:
        sizes = [int(x) for x in args.sizes.split(",") if x.strip()]
    except ValueError:
        sizes = []
    if not sizes or not all(16 <= s <= 1024 for s in sizes) or not 0 < args.every <= 60:
        print("--sizes: ints in [16, 1024]; --every in (0, 60] s", file=sys.stderr)
        return 2

    import mujoco

    from robot.kinematics.model import load_model
    from robot.kinematics.rcm_ik import RcmIkSolver
    from robot.sim.look import load_look
    from robot.sim.render import EndoscopeRenderer
    from robot.sim.scene import SceneConfig, build_scene
    from robot.sim.scripts import PressAndWobble
    from robot.sim.simulation import SimConfig, Simulation
    from robot.sim.visual_metrics import crack_count

    ik = RcmIkSolver(load_model())
    script = PressAndWobble()
    states = []
    with Simulation(SimConfig(render_size_px=64)) as sim:
        every = max(1, round(args.every / sim.dt_s))
        for k in range(max(1, round(args.seconds / sim.dt_s))):
            sim.set_solution(script.solve(ik, k * sim.dt_s))
            sim.step()
            if k % every == 0:
                states.append(sim.data.qpos.copy())
    out: dict = {"frames": len(states), "cracks": {}, "frames_with_cracks": {}}
    for look in LOOKS:
        scene = build_scene(SceneConfig(look=load_look(look)))
        m, cfg = scene.model, scene.config
        d = mujoco.MjData(m)
        for size in sizes:
            counts = []
            with EndoscopeRenderer(m, size) as r:
                for qpos in states:
                    d.qpos[:] = qpos
                    mujoco.mj_forward(m, d)
                    c = crack_count(
                        r,
                        d,
                        "endoscope",
                        scene.tissue.body_id,
                        cfg.wall_half_width_m,
                        cfg.tissue.radius_m,
                    )
                    counts.append(c.cracks)
            key = f"{look}_{size}"
            out["cracks"][key] = sum(counts)
            out["frames_with_cracks"][key] = sum(1 for c in counts if c)
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
