"""`silsim run --realtime`: the arguments it adds and what it runs (teleop.run_cli calls in).

Prints the lockstep run's short summary plus the live figures (or one JSON object with
--json); events (dilation declared, watchdog, device lost/back, the end) go to stderr as
they happen. Exit 0 when the run completed or was interrupted with Ctrl-C (its summary is
complete either way), 1 when a fault ended it or a thread stalled (one line on stderr; the
cause is in summary.json).
"""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["add_realtime_arguments", "main"]


def add_realtime_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--realtime",
        action="store_true",
        help="run live: physics, capture (60 FPS), inference (every 10th frame) and haptic "
        "I/O as threads paced on the wall clock; Ctrl-C stops it cleanly",
    )


def print_realtime(summary: dict, file=sys.stdout) -> None:
    rt = summary["realtime"]
    lat, fr = rt["latency"], rt["frames"]

    def f(v, spec=".1f"):
        return "-" if v is None else format(v, spec)

    held = "held real time" if rt["held_real_time"] else f"dilated x{rt['dilation']:.2f}"
    print(
        f"  live: {rt['cause']} ({held}); latency median {f(lat['median_ms'])} p95 "
        f"{f(lat['p95_ms'])} p99 {f(lat['p99_ms'])} ms; capture {rt['capture_hz']:.1f} Hz, "
        f"inference {rt['inference_hz']:.2f} Hz; frames dropped {fr['dropped']} of "
        f"{fr['due']}",
        file=file,
    )


def main(args: argparse.Namespace) -> int:
    from teleop.realtime.run import run_realtime
    from teleop.run_cli import print_summary

    if getattr(args, "strip", False):
        from teleop.errors import ConfigError

        raise ConfigError("--strip", True, "a lockstep run (not with --realtime)")
    report = run_realtime(
        args.scenario,
        estimator=args.estimator,
        seed=args.seed,
        seconds=args.seconds,
        model=args.model,
        out=args.out,
    )
    s = report.summary
    if args.json:
        print(json.dumps(s))
    else:
        if "rcm_error_max_m" in s:
            print_summary(s)
        print_realtime(s)
        if args.out:
            print(f"  wrote {args.out}/trace.csv, summary.json and plots")
    from teleop.realtime.result import exit_status

    return exit_status(report.result, "silsim run --realtime")
