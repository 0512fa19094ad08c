"""`silsim dataset`: render a labelled force dataset from the bench indentation scene."""

from __future__ import annotations

import argparse
import json
import time

from perception.data.generation import PROTOCOLS, REGIMES, generate_dataset

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, help="dataset folder (resumes if it exists)")
    parser.add_argument("--sequences", type=int, default=40, help="sequences (videos) [40]")
    parser.add_argument("--seed", type=int, default=0, help="seed of every draw [0]")
    parser.add_argument(
        "--size",
        type=int,
        default=None,
        help="image size [px] (default: the protocol's, 128 for paper)",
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
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def main(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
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
            f"{result.frames} frames in {result.sequences} sequences at {result.root} "
            f"({result.sequences_generated} generated now, {figures['wall_s']} s)"
        )
    return 0
