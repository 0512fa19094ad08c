"""`silsim bench view`: what the live view (and the replay recorder) cost the loop, measured
side by side: the same scripted run without an observer, with the live view, with the
recorder, interleaved `--repeats` times; the figure is the median wall time of the loop's
ticks with the observer over the median without, minus one.

The loop is `teleop.view.demo.DemoRun` (simulation, RCM IK, oracle estimate, haptic mapping;
no rendering, so the loop is fast and the observer's share is the largest it gets). The live
view's processes start before the timed part; no browser is connected. `cpu_s` is this
process's CPU time (the loop's and the observers' threads); `live_viewer_processes_cpu_s`
that of the live view's drawing process and meshcat's server, start-up included.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

__all__ = ["add_arguments", "main"]

MODES = ("none", "live", "record")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seconds", type=float, default=4.0, help="simulated seconds a run")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each mode, interleaved")
    parser.add_argument("--live-rate-hz", type=float, default=None, help="the live view's rate")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _children_cpu_s() -> float:
    """CPU time of this process's finished children (and theirs) [s]."""
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _timed(run: object, observers: list) -> tuple[float, float]:
    """Wall time and this process's CPU time (all threads) of the run's ticks and the
    observers' on_tick [s] (building the simulation and closing excluded)."""
    ticks = run.ticks()  # type: ignore[attr-defined]
    state = next(ticks)  # the simulation is built: start the clocks here
    t0, c0 = time.perf_counter(), time.process_time()
    while True:
        for obs in observers:
            obs.on_tick(state)
        try:
            state = next(ticks)
        except StopIteration:
            break
    return time.perf_counter() - t0, time.process_time() - c0


def main(args: argparse.Namespace) -> int:
    import tempfile

    from teleop.view.config import ViewConfig
    from teleop.view.demo import DemoRun
    from teleop.view.errors import InvalidViewOption
    from teleop.view.live import LiveView
    from teleop.view.mesh import grid_faces
    from teleop.view.recorder import ReplayRecorder

    if not args.seconds > 0 or args.repeats < 1:
        raise InvalidViewOption("--seconds/--repeats", (args.seconds, args.repeats), "> 0, >= 1")
    cfg = ViewConfig() if args.live_rate_hz is None else ViewConfig(live_rate_hz=args.live_rate_hz)
    run = DemoRun(seconds=args.seconds)
    walls: dict[str, list[float]] = {m: [] for m in MODES}
    cpus: dict[str, list[float]] = {m: [] for m in MODES}
    server_cpu: list[float] = []
    live_stats = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeats):
            for mode in MODES:
                if mode == "none":
                    wall, cpu = _timed(run, [])
                elif mode == "live":
                    c0 = _children_cpu_s()
                    with LiveView(faces=grid_faces(225), config=cfg) as view:
                        wall, cpu = _timed(run, [view])
                    server_cpu.append(_children_cpu_s() - c0)
                    live_stats.append(view.stats)
                else:
                    rec = ReplayRecorder(tmp, config=cfg)
                    wall, cpu = _timed(run, [rec])
                    rec.close()
                walls[mode].append(wall)
                cpus[mode].append(cpu)
    base = statistics.median(walls["none"])
    out = {
        "seconds": args.seconds,
        "repeats": args.repeats,
        "live_rate_hz": cfg.live_rate_hz,
        "replay_rate_hz": cfg.replay_rate_hz,
        "wall_s": walls,
        "cpu_s": cpus,
        "live_viewer_processes_cpu_s": server_cpu,
        "live_cost": statistics.median(walls["live"]) / base - 1.0,
        "record_cost": statistics.median(walls["record"]) / base - 1.0,
        "live_cpu_cost": (statistics.median(cpus["live"]) - statistics.median(cpus["none"])) / base,
        "live_cost_paired": statistics.median(
            [w / b - 1.0 for w, b in zip(walls["live"], walls["none"], strict=True)]
        ),
        "live_drawn": [s.drawn for s in live_stats],
        "live_replaced": [s.replaced for s in live_stats],
        "live_draw_ms_mean": [1e3 * s.draw_s_total / max(s.drawn, 1) for s in live_stats],
        "live_on_tick_us_mean": [
            1e6 * s.on_tick_s_total / max(round(args.seconds * run.control_rate_hz), 1)
            for s in live_stats
        ],
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"loop {base:.2f} s for {args.seconds:g} s; live view +{100 * out['live_cost']:.1f} %"
            f", recorder +{100 * out['record_cost']:.1f} %"
        )
    return 0
