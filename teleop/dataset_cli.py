"""`silsim dataset`: perception's generator, with the loop's sequence runner for --scene robot.

perception owns the data set (plans, folder, labels, resume); the robot scene is recorded
through the teleoperation loop, which lives here, so this entry point hands it the runner.
"""

from __future__ import annotations

import argparse

from perception.data import cli as perception_cli

__all__ = ["add_arguments", "main"]

add_arguments = perception_cli.add_arguments


def main(args: argparse.Namespace) -> int:
    run_sequence = None
    if args.scene == "robot":
        from teleop.dataset_runner import run_sequence
    return perception_cli.main(args, run_sequence=run_sequence)
