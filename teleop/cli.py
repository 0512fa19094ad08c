"""The one `silsim` entry point.

Each subcommand lives in the package that owns it, as a module with two functions:
`add_arguments(parser: argparse.ArgumentParser) -> None` and `main(args) -> int`.
Modules are imported only when their subcommand runs, so `silsim --help` stays fast and
`robot`/`haptics` commands work without torch. User errors (any package's root error) print
one line on stderr and exit 2; no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

# subcommand -> (module, one-line help). "bench X" entries become `silsim bench X`.
COMMANDS: dict[str, tuple[str, str]] = {
    "rcm-check": ("robot.cli.rcm_check", "sample the workspace, solve RCM IK, check every bound"),
    "dataset": (
        "teleop.dataset_cli",
        "render a labelled force dataset (bench, or the robot via the loop)",
    ),
    "train": ("perception.training.cli", "train the force regressor on a dataset"),
    "quantize": (
        "perception.runtime.quantize",
        "write a checkpoint's int8 backbone (the live loop's fast path)",
    ),
    "evaluate": (
        "perception.evaluation.cli",
        "evaluate a checkpoint: metrics, plots, stress tests",
    ),
    "run": ("teleop.run_cli", "run a teleoperation scenario headless: trace, summary, plots"),
    "session": ("teleop.session_cli", "a scored surgeon-training session: report JSON/PNG/HTML"),
    "sweep": ("teleop.sweep_cli", "a grid of runs (scenarios x seeds x trainees x estimators)"),
    "replay": ("teleop.view.cli", "the replay page (self-contained HTML) of a run's output folder"),
}
BENCHES: dict[str, tuple[str, str]] = {
    "haptics": ("haptics.bench", "lag/noise of the 5-sample mean vs the Kalman smoother"),
    "sim": ("robot.cli.bench", "physics steps/s, real-time factor and render cost"),
    "perception": (
        "perception.evaluation.bench",
        "per-prediction latency at the shipped and 384 px sizes",
    ),
    "run": ("teleop.bench", "loop glue cost vs the bare simulation, real-time factor"),
    "view": ("teleop.view.bench", "what the live view and the replay recorder cost the loop"),
    "latency": (
        "teleop.realtime.bench_latency",
        "camera-to-haptic latency of the live (real-time) loop, stages, drops, CPU",
    ),
    "soak": (
        "teleop.realtime.bench_soak",
        "the live loop for minutes: memory growth, latency drift, drops over time",
    ),
}


def _user_errors() -> tuple[type[Exception], ...]:
    """Every package's root error (importing the errors modules is cheap)."""
    from haptics.errors import HapticsError
    from perception.errors import PerceptionError
    from robot.errors import RobotError
    from teleop.errors import TeleopError

    return (RobotError, HapticsError, PerceptionError, TeleopError)


def _first_word(argv: Sequence[str]) -> str | None:
    return next((a for a in argv if not a.startswith("-")), None)


def _add_table(
    subparsers: argparse._SubParsersAction, table: dict[str, tuple[str, str]], wanted: str | None
) -> None:
    """One parser per entry; only the wanted one imports its module for its arguments."""
    for name, (module, help_) in table.items():
        if name == wanted:
            parser = subparsers.add_parser(name, help=help_, description=help_)
            importlib.import_module(module).add_arguments(parser)
        else:
            parser = subparsers.add_parser(name, help=help_, add_help=False)
        parser.set_defaults(_module=module)


def build_parser(argv: Sequence[str]) -> argparse.ArgumentParser:
    """The parser; only the module of the subcommand named in argv is imported."""
    parser = argparse.ArgumentParser(prog="silsim", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    wanted = _first_word(argv)
    _add_table(sub, COMMANDS, wanted)
    bench = sub.add_parser("bench", help="benchmarks that print their figures as JSON")
    bench_sub = bench.add_subparsers(dest="bench", required=True, metavar="BENCH")
    rest = list(argv)[list(argv).index("bench") + 1 :] if wanted == "bench" else []
    _add_table(bench_sub, BENCHES, _first_word(rest))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser(argv).parse_args(argv)
    try:
        return int(importlib.import_module(args._module).main(args))
    except _user_errors() as exc:
        print(f"silsim {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
