"""Indent the bench tissue once (ramped), print the force, optionally save an endoscope frame.

    python examples/bench_indent.py [--depth-mm 8] [--png out.png]
"""

from __future__ import annotations

import argparse

import robot  # noqa: F401  (sets MUJOCO_GL=egl before mujoco loads)
from robot.bench_scene import BenchConfig, BenchScene


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--depth-mm", type=float, default=8.0)
    parser.add_argument("--view", default="oblique")
    parser.add_argument("--png", default=None, help="save the endoscope frame at full depth")
    args = parser.parse_args(argv)
    with BenchScene(BenchConfig(size_px=256)) as scene:
        scene.set_target(depth_m=args.depth_mm / 1e3)
        samples = scene.run_until_settled()
        f = scene.contact_force()
        print(f"t={scene.time_s:.3f} s depth={scene.depth_m * 1e3:.2f} mm "
              f"force={f.force_n:.3f} N (normal {f.normal_n:.3f} N) after {len(samples)} steps")
        if args.png:
            import cv2

            cv2.imwrite(args.png, scene.render(args.view).image[:, :, ::-1])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
