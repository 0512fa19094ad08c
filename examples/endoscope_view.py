"""Run the scripted press-and-wobble motion to time T and save the endoscope frame as a PNG.

python examples/endoscope_view.py --t 3.0 --out docs/endoscope_view.png
"""

from __future__ import annotations

import argparse

import robot  # noqa: F401  (sets MUJOCO_GL=egl before mujoco loads)
from robot.kinematics.model import load_model
from robot.kinematics.rcm_ik import RcmIkSolver
from robot.sim.scripts import PressAndWobble
from robot.sim.simulation import SimConfig, Simulation


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t", type=float, default=3.0, help="sim time of the frame [s]")
    parser.add_argument("--size", type=int, default=384, help="image size [px]")
    parser.add_argument("--out", default="endoscope_view.png")
    args = parser.parse_args(argv)
    import cv2

    ik = RcmIkSolver(load_model())
    script = PressAndWobble()
    with Simulation(SimConfig(render_size_px=args.size)) as sim:
        for k in range(max(1, round(args.t / sim.dt_s))):
            sim.set_solution(script.solve(ik, k * sim.dt_s))
            sim.step()
        frame = sim.render()
        r = sim.reading()
        cv2.imwrite(args.out, frame.image[:, :, ::-1])
        print(
            f"t={frame.t_exposure_s:.3f} s right tip force {r.tools['right'].contact.force_n:.2f}"
            f" N -> {args.out}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
