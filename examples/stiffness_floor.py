"""How well can ANY estimator that reads indentation depth know the force, when the tissue's
stiffness is randomised over the dataset's documented range and not visible?

For each stiffness draw (the dataset generator's randomiser), ramp the bench tool to 10.5 mm
and record force vs depth. A depth oracle (exact depth, unknown stiffness) predicts the mean
force over draws at that depth; its error over true forces uniform in 0-5 N is the floor an
image-only estimator cannot beat from depth cues alone.

    python examples/stiffness_floor.py [--draws 12] [--seed 1000] [--json]
"""

from __future__ import annotations

import argparse
import json
from typing import NamedTuple

import numpy as np

import robot  # noqa: F401  (sets MUJOCO_GL=egl before mujoco loads)
from robot.sim.bench_scene import BenchConfig, BenchScene

DEPTH_MAX_M = 0.0105


class StiffnessFloor(NamedTuple):
    draws: int
    force_at_6mm_n: list[float]
    """Force at 6 mm depth for each draw [N]: the spread the image cannot see."""
    depth_oracle_mae_n: float
    depth_oracle_mae_by_1n_bin: dict[str, float]


def force_depth_curves(draws: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(depth [m], force [N]) of one slow ramp per stiffness draw."""
    curves = []
    for k in range(draws):
        with BenchScene(BenchConfig(size_px=32)) as scene:
            scene.randomizer().apply(seed + k)
            scene.set_target(depth_m=DEPTH_MAX_M)
            samples = scene.step(round(6.0 / scene.model.opt.timestep))
        curves.append(
            (np.array([s.depth_m for s in samples]), np.array([s.force_n for s in samples]))
        )
    return curves


def stiffness_floor(draws: int = 12, seed: int = 1000) -> StiffnessFloor:
    curves = force_depth_curves(draws, seed)
    grid = np.linspace(0.0, DEPTH_MAX_M, 400)
    forces = np.array([np.maximum.accumulate(np.interp(grid, d, f)) for d, f in curves])
    oracle = forces.mean(axis=0)  # best depth-only prediction under a uniform stiffness prior
    errors: dict[int, list[float]] = {}
    for curve in forces:
        for f_true in np.linspace(0.05, 4.95, 99):
            if curve[-1] >= f_true:
                depth_index = int(np.searchsorted(curve, f_true))
                errors.setdefault(int(f_true), []).append(abs(oracle[depth_index] - f_true))
    every = [e for v in errors.values() for e in v]
    return StiffnessFloor(
        draws=draws,
        force_at_6mm_n=[round(float(np.interp(0.006, grid, c)), 3) for c in forces],
        depth_oracle_mae_n=float(np.mean(every)),
        depth_oracle_mae_by_1n_bin={
            f"{k}-{k + 1}": round(float(np.mean(v)), 3) for k, v in sorted(errors.items())
        },
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=12)
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    floor = stiffness_floor(args.draws, args.seed)
    if args.json:
        print(json.dumps(floor._asdict()))
    else:
        print(f"force at 6 mm over {floor.draws} stiffness draws: {floor.force_at_6mm_n} N")
        print(
            f"depth-oracle MAE: {floor.depth_oracle_mae_n:.3f} N "
            f"(by 1 N bin: {floor.depth_oracle_mae_by_1n_bin})"
        )


if __name__ == "__main__":
    main()
