"""The deformation signal in the bench scene (the data sets' scene), per view and look.

The bench tool hovers 2 mm above the tissue, then holds each force level (the scene's own
closed loop); each state is rendered in every view and look (looks are visual only, so the
states are shared) and the signal is the mean absolute pixel change [DN of 255] against the
hovering frame over the tissue pixels within 10 mm of the contact, tool pixels masked.

python examples/bench_deformation_signal.py --json
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

import robot  # noqa: F401  (sets MUJOCO_GL=egl before mujoco loads)

LOOKS = ("reference", "endoscope")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=256, help="image size [px]")
    parser.add_argument("--levels", default="1,2,3,4", help="force levels [N], comma separated")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    try:
        levels = [float(x) for x in args.levels.split(",") if x.strip()]
    except ValueError:
        levels = []
    if not levels or not all(0.1 <= lv <= 5.0 for lv in levels) or not 32 <= args.size <= 1024:
        print("--levels: numbers in [0.1, 5] N; --size in [32, 1024]", file=sys.stderr)
        return 2

    import mujoco

    from robot.sim.bench_scene import VIEWS, BenchConfig, BenchScene
    from robot.sim.look import load_look
    from robot.sim.visual_metrics import deformation_signal, near_point_mask

    states = []
    with BenchScene(BenchConfig(size_px=args.size)) as scene:
        scene.set_target(depth_m=-0.002)
        scene.run_until_settled()
        states.append((0.0, scene.data.qpos.copy()))
        for level in levels:
            scene.hold_force(level)
            scene.run_until_settled()
            states.append((scene.contact_force().force_n, scene.data.qpos.copy()))
        top = scene.config.tissue.radius_m
        contact_w = np.array(scene.config.tissue_pos_m) + np.array([0.0, 0.0, top])
    out: dict = {"size_px": args.size, "force_n": [round(f, 3) for f, _ in states[1:]]}
    for look in LOOKS:
        with BenchScene(BenchConfig(size_px=args.size, look=load_look(look))) as scene:
            m, d, r = scene.model, scene.data, scene._renderer
            frames: dict[str, list] = {v: [] for v in VIEWS}
            regions = {}
            for k, (force_n, qpos) in enumerate(states):
                d.qpos[:] = qpos
                mujoco.mj_forward(m, d)
                for v in VIEWS:
                    image = scene.render(v).image
                    seg = r.render_segmentation(d, v)
                    if k == 0:
                        regions[v] = near_point_mask(r, d, v, contact_w, 0.010)
                    frames[v].append((force_n, image, seg))
            out[look] = {
                v: [
                    round(x, 3)
                    for x in deformation_signal(
                        m, frames[v][0][1:], frames[v][1:], regions[v], 0.010
                    ).signal_dn
                ]
                for v in VIEWS
            }
    out["ratio"] = {
        v: [
            round(b / a, 3) if a > 0 else None
            for a, b in zip(out["reference"][v], out["endoscope"][v], strict=True)
        ]
        for v in out["endoscope"]
    }
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
