"""Run the scripted press-and-wobble motion to time T and save the endoscope frame as a PNG.

python examples/endoscope_view.py --t 3.0 --out docs/endoscope_view.png
python examples/endoscope_view.py --t 3.0 --optics dataset --out view_through_a_lens.png

`--look` picks the drawing (robot.sim.look: endoscope, the default, or reference, the
renderer before the watertight skin); `--optics dataset` renders through one lens draw of
the data sets' randomisation (barrel distortion, vignetting, white balance, sensor noise).
"""

from __future__ import annotations

import argparse
import sys

import robot  # noqa: F401  (sets MUJOCO_GL=egl before mujoco loads)
from robot.errors import RobotError
from robot.kinematics.model import load_model
from robot.kinematics.rcm_ik import RcmIkSolver
from robot.sim.scripts import PressAndWobble
from robot.sim.simulation import SimConfig, Simulation


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t", type=float, default=3.0, help="sim time of the frame [s]")
    parser.add_argument("--size", type=int, default=384, help="image size [px]")
    parser.add_argument("--look", default="endoscope", help="robot.sim.look name")
    parser.add_argument("--optics", choices=("none", "dataset"), default="none")
    parser.add_argument("--seed", type=int, default=0, help="lens draw (with --optics dataset)")
    parser.add_argument("--out", default="endoscope_view.png")
    args = parser.parse_args(argv)
    import cv2
    import numpy as np

    from robot.sim.look import load_look
    from robot.sim.randomize import DATASET_RANDOMIZATION
    from robot.sim.scene import SceneConfig

    try:
        config = SimConfig(render_size_px=args.size, scene=SceneConfig(look=load_look(args.look)))
    except RobotError as exc:
        print(exc, file=sys.stderr)
        return 2
    ik = RcmIkSolver(load_model())
    script = PressAndWobble()
    with Simulation(config) as sim:
        if args.optics == "dataset":
            fovy = float(sim.model.cam_fovy[sim.model.camera("endoscope").id])
            lens = DATASET_RANDOMIZATION.optics.draw(np.random.default_rng(args.seed), fovy)
            sim.renderer.set_optics(lens)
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
