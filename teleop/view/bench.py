"""`silsim bench view`: what the live view (and the replay recorder) cost the lockstep loop,
measured side by side: the same scenario, seed and estimator run with no observer, with the
live view (`--viz`), with the replay recorder (`--html`) and with no observer again,
interleaved `--repeats` times in one process, so each mode sees the same machine load.

The figure per run is the loop's own wall time (`LoopResult.wall_s`: the ticks; set-up and
closing excluded). `live_cost_paired`: the median over repetitions of
live / mean(none, none_again) - 1; `noise_paired` (none_again / none - 1) is the machine's
noise floor for it; `live_cost` = median(live) / median(none) - 1; `live_cpu_cost`: the
loop process's extra CPU time (all its threads) over its wall time.

Runs of 10 simulated seconds (the default; ~2 s of wall time with the oracle): in runs of
3 s (~0.5 s wall) the first draws overlap the viewer processes' settling after start-up
and the figure reads +14-16 % where 10 s runs read within the noise.

The oracle estimator (the default) renders no frames, so the loop is at its fastest and an
observer's share the largest it gets; the recorder makes the loop render the estimator's
frames (6 Hz) for the page, which is most of its cost. The live view's processes start
before the timed part; no browser is connected. `live_viewer_cpu_s`: the live view's
drawing process and meshcat's server (start-up included).
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time

from teleop.estimators.base import ESTIMATORS

__all__ = ["MODES", "add_arguments", "main"]

MODES = ("none", "live", "record", "none_again")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", default="overload", help="a scenario (default overload)")
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds a run [10]")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each mode, interleaved")
    parser.add_argument("--estimator", choices=ESTIMATORS, default="oracle")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--live-rate-hz", type=float, default=None, help="the live view's rate")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _children_cpu_s() -> float:
    """CPU time of this process's finished children (and theirs) [s]."""
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _one(args: argparse.Namespace, mode: str, cfg: object, tmp: str) -> tuple[float, float, dict]:
    """One run in `mode`: the loop's wall time, this process's CPU time, the observer's info."""
    from teleop.estimators.factory import make_estimator
    from teleop.loop import LockstepLoop
    from teleop.scenarios.scenario import load_scenario
    from teleop.view import LiveView, ReplayRecorder, flex_faces

    sc = load_scenario(args.scenario)
    est = make_estimator(args.estimator, seed=args.seed, oracle=sc.oracle)
    rec = ReplayRecorder(tmp, config=cfg, write_on_close=False) if mode == "record" else None
    loop = LockstepLoop(
        sc, est, seed=args.seed, seconds=args.seconds, observers=[rec] if rec else []
    )
    faces = flex_faces(loop.sim.model, loop.sim.scene.tissue.flex_id)
    info: dict = {}
    view = None
    c_children = _children_cpu_s()
    if mode == "live":
        view = LiveView(faces=faces, config=cfg)
        view.connect()
        loop.observers.append(view)
    c0 = time.process_time()
    try:
        res = loop.run()
    finally:
        est.close()
    cpu = time.process_time() - c0
    if view is not None:  # closed by the loop
        info = {"stats": view.stats._asdict(), "viewer_cpu_s": _children_cpu_s() - c_children}
    if rec is not None:
        info = {"display_samples": len(rec.recording().t_s)}
    return res.wall_s, cpu, info


def main(args: argparse.Namespace) -> int:
    from teleop.view.config import ViewConfig
    from teleop.view.errors import InvalidViewOption

    if not args.seconds > 0 or args.repeats < 1:
        raise InvalidViewOption("--seconds/--repeats", (args.seconds, args.repeats), "> 0, >= 1")
    cfg = ViewConfig() if args.live_rate_hz is None else ViewConfig(live_rate_hz=args.live_rate_hz)
    walls: dict[str, list[float]] = {m: [] for m in MODES}
    cpus: dict[str, list[float]] = {m: [] for m in MODES}
    live: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeats):
            for mode in MODES:
                wall, cpu, info = _one(args, "none" if mode == "none_again" else mode, cfg, tmp)
                walls[mode].append(wall)
                cpus[mode].append(cpu)
                if mode == "live":
                    live.append(info)
    med = {m: statistics.median(v) for m, v in walls.items()}
    out = {
        "scenario": args.scenario,
        "estimator": args.estimator,
        "seconds": args.seconds,
        "repeats": args.repeats,
        "live_rate_hz": cfg.live_rate_hz,
        "replay_rate_hz": cfg.replay_rate_hz,
        "wall_s": walls,
        "cpu_s": cpus,
        "live_cost": med["live"] / med["none"] - 1.0,
        "live_cost_paired": statistics.median(
            [
                w / ((a + b) / 2) - 1.0
                for w, a, b in zip(walls["live"], walls["none"], walls["none_again"], strict=True)
            ]
        ),
        "noise_paired": statistics.median(
            [b / a - 1.0 for a, b in zip(walls["none"], walls["none_again"], strict=True)]
        ),
        "live_cpu_cost": (statistics.median(cpus["live"]) - statistics.median(cpus["none"]))
        / med["none"],
        "record_cost": med["record"] / med["none"] - 1.0,
        "live_drawn": [x["stats"]["drawn"] for x in live],
        "live_replaced": [x["stats"]["replaced"] for x in live],
        "live_on_tick_s": [x["stats"]["on_tick_s_total"] for x in live],
        "live_viewer_cpu_s": [x["viewer_cpu_s"] for x in live],
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"{args.scenario} ({args.estimator}), {args.seconds:g} s x {args.repeats}: loop "
            f"{med['none']:.2f} s; live view {100 * out['live_cost_paired']:+.1f} % (paired; "
            f"noise {100 * out['noise_paired']:+.1f} %), recorder "
            f"{100 * out['record_cost']:+.1f} %"
        )
    return 0
