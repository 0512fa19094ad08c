"""Render cost of the endoscope view per look, measured side by side (interleaved frames).

The robot scene's state at `--t` seconds of the scripted press-and-wobble motion is rendered
by one EndoscopeRenderer per configuration, round-robin, `--frames` times each:
"reference" (the renderer before the skin), "endoscope" (the default look, no lens) and
"endoscope+optics" (the default look through a data-set lens draw: distortion, vignetting,
white balance, noise) and "endoscope_all_geoms" (the default look without skipping the geoms
the lens cannot see: the skin's own cost). The time is `EndoscopeRenderer.render` (scene
update, skin, GL draw, read-back, lens). Ratios are against "reference" at the same size:
of the medians over the whole run, the median of per-round ratios (rounds of 10 frames
each), which a machine whose load drifts disturbs less, and of the process CPU time per
frame (this process's threads, llvmpipe's included), which other processes disturb least.

python examples/render_cost.py --json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace

import numpy as np

import robot  # noqa: F401  (sets MUJOCO_GL=egl before mujoco loads)

_ROUND = 10
"""Frames per configuration in one round of the per-round ratio."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="128,384", help="image sizes [px], comma separated")
    parser.add_argument("--frames", type=int, default=200, help="frames per configuration")
    parser.add_argument("--t", type=float, default=3.0, help="sim time of the state [s]")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    try:
        sizes = [int(x) for x in args.sizes.split(",") if x.strip()]
    except ValueError:
        print(f"--sizes: comma-separated ints, got {args.sizes!r}", file=sys.stderr)
        return 2
    if not sizes or not all(16 <= s <= 1024 for s in sizes) or not 1 <= args.frames <= 10000:
        print("--sizes: each in [16, 1024]; --frames in [1, 10000]", file=sys.stderr)
        return 2

    import mujoco

    from robot.kinematics.model import load_model
    from robot.kinematics.rcm_ik import RcmIkSolver
    from robot.sim.look import load_look
    from robot.sim.randomize import DATASET_RANDOMIZATION
    from robot.sim.render import EndoscopeRenderer
    from robot.sim.scene import SceneConfig, build_scene
    from robot.sim.scripts import PressAndWobble
    from robot.sim.simulation import SimConfig, Simulation

    ik = RcmIkSolver(load_model())
    script = PressAndWobble()
    with Simulation(SimConfig(render_size_px=64)) as sim:
        for k in range(max(1, round(args.t / sim.dt_s))):
            sim.set_solution(script.solve(ik, k * sim.dt_s))
            sim.step()
        qpos = sim.data.qpos.copy()
        fovy = float(sim.model.cam_fovy[sim.model.camera("endoscope").id])
    optics = DATASET_RANDOMIZATION.optics.draw(np.random.default_rng(0), fovy)
    endoscope = load_look("endoscope")
    configs = {
        "reference": (load_look("reference"), None),
        "endoscope": (endoscope, None),
        "endoscope+optics": (endoscope, optics),
        # The skin's own cost: the same look drawing every geom, as the reference does.
        "endoscope_all_geoms": (replace(endoscope, cull_above_lens=False), None),
    }
    scenes = {}
    for name, (look, _) in configs.items():
        scene = build_scene(SceneConfig(look=look))
        data = mujoco.MjData(scene.model)
        data.qpos[:] = qpos
        mujoco.mj_forward(scene.model, data)
        scenes[name] = (scene.model, data)
    out: dict = {
        "t_s": args.t,
        "frames": args.frames,
        "median_ms": {},
        "p95_ms": {},
        "ratio": {},
        "ratio_per_round_median": {},
        "cpu_median_ms": {},
        "cpu_ratio": {},
        "frame_mean_dn": {},
        "frame_diff_from_endoscope_dn": {},
    }
    for size in sizes:
        renderers = {
            name: EndoscopeRenderer(scenes[name][0], size, optics=configs[name][1])
            for name in configs
        }
        times: dict[str, list[float]] = {name: [] for name in configs}
        cpu: dict[str, list[float]] = {name: [] for name in configs}
        last: dict[str, object] = {}
        try:
            for name, r in renderers.items():  # warm up: contexts, textures, lens maps
                for _ in range(3):
                    r.render(scenes[name][1], "endoscope")
            for _ in range(args.frames):
                for name, r in renderers.items():
                    c0, t0 = time.process_time(), time.perf_counter()
                    last[name] = r.render(scenes[name][1], "endoscope")
                    times[name].append(time.perf_counter() - t0)
                    cpu[name].append(time.process_time() - c0)
            # Ratios within rounds of _ROUND frames: the machine's load drifts between rounds.
            rounds = {
                n: np.median(np.array(t[: len(t) // _ROUND * _ROUND]).reshape(-1, _ROUND), 1)
                for n, t in times.items()
            }
        finally:
            for r in renderers.values():
                r.close()
        med = {n: float(np.median(t)) * 1e3 for n, t in times.items()}
        # what was drawn (the last frame's mean digital number, and its mean absolute
        # difference from the default look's): the looks differ, the cull does not show
        out["frame_mean_dn"][str(size)] = {
            n: round(float(f.image.mean()), 3) for n, f in last.items()
        }
        shown = last["endoscope"].image.astype(np.int16)
        out["frame_diff_from_endoscope_dn"][str(size)] = {
            n: round(float(np.abs(f.image.astype(np.int16) - shown).mean()), 3)
            for n, f in last.items()
        }
        out["median_ms"][str(size)] = {n: round(v, 3) for n, v in med.items()}
        out["p95_ms"][str(size)] = {
            n: round(float(np.percentile(t, 95)) * 1e3, 3) for n, t in times.items()
        }
        out["ratio"][str(size)] = {n: round(v / med["reference"], 3) for n, v in med.items()}
        cpu_med = {n: float(np.median(t)) * 1e3 for n, t in cpu.items()}
        out["cpu_median_ms"][str(size)] = {n: round(v, 3) for n, v in cpu_med.items()}
        out["cpu_ratio"][str(size)] = {
            n: round(v / cpu_med["reference"], 3) for n, v in cpu_med.items()
        }
        if len(rounds["reference"]):
            out["ratio_per_round_median"][str(size)] = {
                n: round(float(np.median(r / rounds["reference"])), 3) for n, r in rounds.items()
            }
    if args.json:
        print(json.dumps(out))
    else:
        for key in ("median_ms", "ratio", "ratio_per_round_median", "cpu_ratio"):
            for size, row in out[key].items():
                print(f"{key} {size} px: {row}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
