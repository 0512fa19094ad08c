"""How well can ANY estimator that reads indentation depth know the force, when the tissue's
stiffness is randomised over the dataset's documented range and not visible?

For each stiffness draw (the dataset generator's randomiser), ramp the bench tool to 10.5 mm
and record force vs depth. A depth oracle (exact depth, unknown stiffness) predicts the mean
force over draws at that depth; its error over true forces uniform in 0-5 N is the floor an
image-only estimator cannot beat from depth cues alone. The same oracle on a data set's own
frames is `oracle_floor_mae_n` in `silsim evaluate`'s metrics.json (cross-specimen regime);
the logic lives in perception.evaluation.oracle_floor.

    python examples/stiffness_floor.py [--draws 12] [--seed 1000] [--json]
"""

from __future__ import annotations

import argparse
import json

import robot  # noqa: F401  (sets MUJOCO_GL=egl before mujoco loads)
from perception.evaluation.oracle_floor import stiffness_floor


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
