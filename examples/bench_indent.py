"""Indent the bench tissue once (ramped), print the force; optionally a load/unload sweep table
and an endoscope frame.

    python examples/bench_indent.py [--depth-mm 8] [--sweep] [--png out.png]
"""

from __future__ import annotations

import argparse

import numpy as np

import robot  # noqa: F401  (sets MUJOCO_GL=egl before mujoco loads)
from robot.sim.bench_scene import BenchConfig, BenchScene
from robot.sim.guards import warning_counts


def _sweep(scene: BenchScene, depth_m: float) -> None:
    """Load to depth_m and back at the scene's ramp speed; print force vs depth both ways."""
    scene.set_target(depth_m=depth_m)
    load = np.array([(s.depth_m, s.force_n, s.depth_cmd_m) for s in scene.run_until_settled()])
    scene.set_target(depth_m=-scene.config.clearance_m)
    unload = np.array([(s.depth_m, s.force_n) for s in scene.run_until_settled()])[::-1]
    ramp = np.r_[True, np.diff(load[:, 2]) > 0]
    f_un = np.interp(load[:, 0], unload[:, 0], unload[:, 1])
    sel = load[:, 1] >= 0.5
    print("depth_mm  load_n  unload_n")
    deepest_mm = load[:, 0].max() * 1e3  # measured: the actuator gives ~1 mm at 5 N
    for d in [x for x in (0.4, 1, 2, 3, 4, 5, 6, 7, 8, 9) if x < deepest_mm] + [deepest_mm]:
        print(
            f"{d:8.1f} {np.interp(d / 1e3, load[:, 0], load[:, 1]):7.3f} "
            f"{np.interp(d / 1e3, unload[:, 0], unload[:, 1]):9.3f}"
        )
    print(
        f"max force {load[:, 1].max():.3f} N; smallest step-to-step change while ramping "
        f"{np.diff(load[ramp, 1]).min():+.4f} N; load/unload max difference "
        f"{(np.abs(f_un - load[:, 1])[sel] / load[sel, 1]).max():.2%} (F >= 0.5 N); "
        f"{scene.time_s:.1f} s simulated, MuJoCo warnings {warning_counts(scene.data) or 'none'}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--depth-mm", type=float, default=8.0)
    parser.add_argument("--sweep", action="store_true", help="load and unload, print a table")
    parser.add_argument("--view", default="oblique")
    parser.add_argument("--png", default=None, help="save the endoscope frame at full depth")
    args = parser.parse_args(argv)
    with BenchScene(BenchConfig(size_px=256)) as scene:
        if args.sweep:
            _sweep(scene, args.depth_mm / 1e3)
            return 0
        scene.set_target(depth_m=args.depth_mm / 1e3)
        samples = scene.run_until_settled()
        f = scene.contact_force()
        print(
            f"t={scene.time_s:.3f} s depth={scene.depth_m * 1e3:.2f} mm "
            f"force={f.force_n:.3f} N (normal {f.normal_n:.3f} N) after {len(samples)} steps"
        )
        if args.png:
            import cv2

            cv2.imwrite(args.png, scene.render(args.view).image[:, :, ::-1])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
