"""`silsim dataset`: render a labelled force dataset (bench scene, or the robot scene via the loop).

`--scene robot` records through the teleoperation loop, which perception may not import:
the entry point that owns the loop calls `main(args, run_sequence=...)` with its runner
(perception.data.robot_generation documents the contract); without one it is a clear error.
"""

from __future__ import annotations

import argparse
import json
import time

from perception.data.generation import PROTOCOLS, REGIMES, SIZE_RANGE_PX, generate_dataset
from perception.data.robot_plan import ROBOT_PROTOCOLS, ROBOT_SIZE_RANGE_PX, TOOL_CHOICES
from perception.errors import DatasetWriteError, InvalidConfig

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, help="dataset folder (resumes if it exists)")
    parser.add_argument("--sequences", type=int, default=40, help="sequences (videos) [40]")
    parser.add_argument("--seed", type=int, default=0, help="seed of every draw [0]")
    parser.add_argument(
        "--size",
        type=int,
        default=None,
        help="image size [px] (default: the protocol's: 128 for the bench's paper, 256 for "
        "the robot's)",
    )
    parser.add_argument(
        "--protocol",
        choices=sorted(PROTOCOLS),
        default="paper",
        help="sequence timing: paper (~250 frames/seq) or tiny (tests)",
    )
    parser.add_argument(
        "--regime",
        choices=REGIMES,
        default="specimen",
        help="tissue: specimen (nominal stiffness every sequence, the study's bench; default) "
        "or cross-specimen (stiffness drawn per sequence over the documented range)",
    )
    parser.add_argument(
        "--scene",
        choices=("bench", "robot"),
        default="bench",
        help="bench: the study's bench (one tip, three fixed views; default); robot: the "
        "robot's endoscope, scripted masters through the mapping, IK and simulation",
    )
    parser.add_argument(
        "--tools",
        choices=TOOL_CHOICES,
        default="either",
        help="robot scene: which instrument presses (either: alternating per sequence); the "
        "tissue's fine zone goes under it (both: it stays by the right, and the left reads the "
        "coarse shell near its pinned border, ~3x too stiff)",
    )
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


SCENE_SIZE_RANGE_PX = {"bench": SIZE_RANGE_PX, "robot": ROBOT_SIZE_RANGE_PX}
"""--size each scene's protocol takes [px]."""


def main(args: argparse.Namespace, run_sequence=None) -> int:
    t0 = time.perf_counter()
    lo, hi = SCENE_SIZE_RANGE_PX[args.scene]
    if args.size is not None and not lo <= args.size <= hi:
        raise InvalidConfig("--size", args.size, f"in [{lo}, {hi}] px for --scene {args.scene}")
    if args.scene == "robot":
        from perception.data.robot_generation import generate_robot_dataset

        if run_sequence is None:
            raise DatasetWriteError(
                args.out,
                "the robot scene is recorded through the teleoperation loop; this entry "
                "point has no loop runner (use --scene bench, or the entry point that "
                "passes perception.data.cli.main a run_sequence)",
            )
        protocol = ROBOT_PROTOCOLS[args.protocol]
        if args.size is not None:
            import dataclasses

            protocol = dataclasses.replace(protocol, size_px=args.size)
        result = generate_robot_dataset(
            args.out,
            run_sequence,
            sequences=args.sequences,
            seed=args.seed,
            protocol=protocol,
            regime=args.regime,
            tools=args.tools,
        )
    else:
        result = generate_dataset(
            args.out,
            sequences=args.sequences,
            seed=args.seed,
            protocol=args.protocol,
            size_px=args.size,
            regime=args.regime,
        )
    figures = {**result._asdict(), "wall_s": round(time.perf_counter() - t0, 1)}
    if args.json:
        print(json.dumps(figures))
    else:
        print(
            f"{result.frames} labelled rows (one per instrument and frame) in "
            f"{result.sequences} sequences at {result.root} "
            f"({result.sequences_generated} generated now, {figures['wall_s']} s)"
        )
    return 0
