"""`silsim replay OUT_DIR --html FILE`: the replay page of a run from its output folder
(the `replay.npz` the run's recorder wrote), optionally with a screenshot of it."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from teleop.view.errors import InvalidViewOption

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "out_dir", metavar="OUT_DIR", help="a run's output folder (or its replay.npz)"
    )
    parser.add_argument(
        "--html",
        metavar="FILE",
        default=None,
        help="the page to write (default OUT_DIR/replay.html)",
    )
    parser.add_argument("--title", default="", help="the page's title (default: the folder name)")
    parser.add_argument(
        "--screenshot",
        metavar="PNG",
        default=None,
        help="also save a screenshot (headless Chromium)",
    )
    parser.add_argument("--at", type=float, default=None, metavar="SECONDS", help="screenshot time")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def main(args: argparse.Namespace) -> int:
    from teleop.view.page import write_page
    from teleop.view.replay_data import load_replay

    src = Path(args.out_dir)
    data = load_replay(src)
    folder = src if src.is_dir() else src.parent
    html = Path(args.html) if args.html else folder / "replay.html"
    if args.at is not None and not (math.isfinite(args.at) and args.at >= 0):
        raise InvalidViewOption("--at", args.at, "a time >= 0 s")
    info = write_page(data, html, title=args.title or f"silsim replay: {folder.resolve().name}")
    shot = None
    if args.screenshot:
        from teleop.view.chromium import screenshot

        at = data.duration_s / 2 if args.at is None else args.at
        shot = str(screenshot(html, args.screenshot, fragment=f"t={at:g}"))
    out = {
        "html": str(info.path),
        "bytes": info.bytes,
        "duration_s": round(info.duration_s, 6),
        "display_samples": info.display_samples,
        "tissue_shapes": info.tissue_shapes,
        "endoscope_frames": info.endoscope_frames,
        "screenshot": shot,
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(f"{info.path}: {info.bytes / 1e6:.2f} MB, {info.duration_s:.2f} s of run")
        if shot:
            print(f"screenshot: {shot}")
    return 0
