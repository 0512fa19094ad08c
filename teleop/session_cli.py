"""`silsim session SCENARIO... --trainee PROFILE --out DIR`: a scored training session."""

from __future__ import annotations

import argparse
import json

from teleop.estimators.base import ESTIMATORS

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenarios", nargs="+", help="shipped scenario names or .toml files")
    parser.add_argument(
        "--trainee", required=True, help="a trainee profile (shipped: careful, careless)"
    )
    parser.add_argument("--out", required=True, help="folder for the report and the runs")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--estimator", choices=ESTIMATORS, default="cnn")
    parser.add_argument("--model", default=None, help="a checkpoint for --estimator cnn")
    parser.add_argument("--seconds", type=float, default=None, help="simulated s per scenario")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def main(args: argparse.Namespace) -> int:
    from teleop.session.session import run_session

    rep = run_session(
        args.scenarios,
        args.trainee,
        estimator=args.estimator,
        seed=args.seed,
        model=args.model,
        out=args.out,
        seconds=args.seconds,
    )
    if args.json:
        print(json.dumps(rep.to_json()))
        return 0
    print(f"session of trainee {rep.trainee} ({rep.estimator}): score {rep.score:.1f} / 100")
    for s in rep.scores:
        band = s.time_in_band_true_s
        print(
            f"  {s.scenario:12s} {s.score:5.1f}  peak {s.peak_force_true_n:.2f} N, overloads "
            f"{s.overloads} (warned {s.overloads_warned_in_time}), red "
            f"{band['red']:.2f} s, yellow {band['yellow']:.2f} s, "
            f"false warnings {s.false_warnings}"
        )
    print(f"  report: {args.out}/report.html")
    return 0
