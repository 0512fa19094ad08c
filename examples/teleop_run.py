"""Headless teleoperation run: a scripted SpaceMouse drives a scenario through the lockstep
loop and the run's figures are printed (the same as `silsim run`).

    python examples/teleop_run.py [--scenario overload] [--estimator oracle|cnn]
                                  [--seconds S] [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")


def main(argv: list[str] | None = None) -> int:
    from teleop.run import run_scenario
    from teleop.run_cli import print_summary

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="overload")
    parser.add_argument("--estimator", default="oracle", choices=("oracle", "cnn"))
    parser.add_argument("--seconds", type=float, default=None)
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    report = run_scenario(
        args.scenario, estimator=args.estimator, seconds=args.seconds, out=args.out
    )
    print_summary(report.summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
