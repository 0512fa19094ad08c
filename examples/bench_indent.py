"""Indent the bench tissue once (ramped), print the force; optionally a load/unload sweep table
compared with the 2 mm reference shell, and an endoscope frame.

    python examples/bench_indent.py [--depth-mm 8] [--sweep] [--physics default] [--png out.png]
    python examples/bench_indent.py --physics shell_2mm --sweep --depth-mm 10.8 \\
        --save-curve robot/sim/presets/shell_2mm_force_depth.json   # the reference (~40 s)
"""

from __future__ import annotations

import argparse

import numpy as np

import robot  # noqa: F401  (sets MUJOCO_GL=egl before mujoco loads)
from robot.sim.bench_scene import BenchConfig, BenchScene
from robot.sim.force_depth import indentation_sweep, reference_curve, save_reference_curve
from robot.sim.guards import warning_counts
from robot.sim.tissue import tissue_preset


def _sweep(scene: BenchScene, depth_m: float, physics: str, save: str | None) -> None:
    """Load to depth_m and back at the scene's ramp speed; print force vs depth both ways."""
    sweep = indentation_sweep(scene, depth_m)
    load, unload = sweep.load, sweep.unload
    print("depth_mm  load_n  unload_n")
    deepest_mm = load.depth_m.max() * 1e3  # measured: the actuator gives ~1 mm at 5 N
    for d in [x for x in (0.4, 1, 2, 3, 4, 5, 6, 7, 8, 9) if x < deepest_mm] + [deepest_mm]:
        print(f"{d:8.1f} {load.force_at(d / 1e3):7.3f} {unload.force_at(d / 1e3):9.3f}")
    print(
        f"max force {load.force_n.max():.3f} N; smallest step-to-step change while ramping "
        f"{sweep.ramp_min_step_n:+.4f} N; load/unload max difference {sweep.hysteresis():.2%} "
        f"(F >= 0.5 N); "
        f"{scene.time_s:.1f} s simulated, MuJoCo warnings {warning_counts(scene.data) or 'none'}"
    )
    ref = reference_curve()
    if load.depth_m[-1] >= ref.depth_at(5.0):
        print(
            f"vs the 2 mm reference shell ({physics}): max force deviation "
            f"{sweep.deviation_from(ref):.2%} over 0.5-5 N; depth at 0.5/1/3/5 N "
            + " / ".join(f"{x * 1e3:.2f}" for x in load.depth_at(np.array([0.5, 1, 3, 5])))
            + " mm (reference "
            + " / ".join(f"{x * 1e3:.2f}" for x in ref.depth_at(np.array([0.5, 1, 3, 5])))
            + " mm)"
        )
    if save:
        save_reference_curve(load, save, physics)
        print(f"wrote {save}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--depth-mm", type=float, default=8.0)
    parser.add_argument("--sweep", action="store_true", help="load and unload, print a table")
    parser.add_argument("--physics", default="default", help="tissue preset (tissue.toml)")
    parser.add_argument("--save-curve", default=None, help="with --sweep: write the load curve")
    parser.add_argument("--view", default="oblique")
    parser.add_argument("--png", default=None, help="save the endoscope frame at full depth")
    args = parser.parse_args(argv)
    config = BenchConfig(tissue=tissue_preset(args.physics), size_px=256)
    with BenchScene(config) as scene:
        if args.sweep:
            _sweep(scene, args.depth_mm / 1e3, args.physics, args.save_curve)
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
