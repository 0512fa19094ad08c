"""`silsim sweep`: a grid of runs on a local process pool (default) or a Ray cluster."""

from __future__ import annotations

import argparse
import json

from teleop.errors import ConfigError

__all__ = ["add_arguments", "main"]


def _list(text: str) -> list[str]:
    return [x.strip() for x in text.split(",") if x.strip()]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenarios", default="traction", help="comma-separated scenarios")
    parser.add_argument("--seeds", default="0", help="comma-separated seeds, or A-B (a range)")
    parser.add_argument(
        "--trainees", default="none", help="comma-separated: none, careful, careless"
    )
    parser.add_argument("--estimators", default="oracle", help="comma-separated: cnn, oracle")
    parser.add_argument("--seconds", type=float, default=None, help="simulated s per cell")
    parser.add_argument("--model", default=None, help="a checkpoint for the cnn cells")
    parser.add_argument("--workers", type=int, default=None, help="local processes")
    parser.add_argument(
        "--ray", default=None, metavar="auto|ADDRESS",
        help="run the cells as Ray tasks: 'auto' (a running cluster) or its address",
    )  # fmt: skip
    parser.add_argument("--out", required=True, help="folder for sweep.csv and summary.json")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _seeds(text: str) -> list[int]:
    out = []
    for part in _list(text):
        try:
            if "-" in part:
                a, b = part.split("-", 1)
                out += list(range(int(a), int(b) + 1))
            else:
                out.append(int(part))
        except ValueError:
            raise ConfigError("--seeds", text, "ints separated by commas, or A-B") from None
    return out


def main(args: argparse.Namespace) -> int:
    from teleop.sweep import grid, run_sweep

    cells = grid(
        _list(args.scenarios),
        _seeds(args.seeds),
        _list(args.trainees),
        _list(args.estimators),
        args.seconds,
        args.model,
    )
    if args.workers is not None and args.workers < 1:
        raise ConfigError("--workers", args.workers, ">= 1")
    res = run_sweep(cells, workers=args.workers, ray=args.ray, out=args.out)
    if args.json:
        print(json.dumps(res.summary))
        return 0
    for g in res.summary["groups"]:
        score = g["score"]["mean"] if g["score"] else None
        peak = g["peak_force_true_n"]["mean"] if g["peak_force_true_n"] else None
        print(
            f"  {g['scenario']:12s} {g['trainee']:9s} {g['estimator']:7s} cells {g['cells']}  "
            f"score {'-' if score is None else f'{score:.1f}'}  peak "
            f"{'-' if peak is None else f'{peak:.2f}'} N"
        )
    print(f"  {len(cells)} cells; wrote {args.out}/sweep.csv and summary.json")
    return 0
