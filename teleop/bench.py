"""`silsim bench run`: what the loop costs on top of the bare simulation, side by side.

One process, interleaved repetitions (bare, loop, bare, loop, ...), so both see the same
machine load. The loop runs a scenario in lockstep (masters, mapping, clamp + RCM IK,
physics, the estimator's renders, the estimator at 6 Hz, haptics, trace); the bare
simulation replays the loop's joint targets (no IK) with the same physics steps and renders
the same frames at the same size, nothing else. Figures (medians over the repetitions):

- `overhead_fraction` = loop wall / bare wall - 1: everything the loop adds (IK included);
- `glue_fraction` = (masters + mapping + estimator + haptics + trace time) / bare wall: the
  issue's "glue" (IK and clamping apart, in `solve_fraction`), as the loop's thread spends
  it: the estimator runs on its own thread (teleop.estimate_pipeline), so its part is the
  hand-over and any wait for a result not ready when it takes effect;
- `estimator_cpu_fraction` = the estimator thread's CPU time / bare wall: what it costs the
  second core;
- `real_time_factor_loop` / `_bare`: simulated seconds per wall second.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

from teleop.estimators.base import ESTIMATORS

__all__ = ["add_arguments", "bench_run", "main"]


def _bare(scenario, sim_config, ticks, steps_per_tick, every, render, frames_wanted) -> float:
    from robot.sim.simulation import Simulation

    sim = Simulation(sim_config)
    try:
        if render:
            sim.render()
        wall0 = time.perf_counter()
        for targets in ticks:
            sim.set_targets(targets)
            for _ in range(steps_per_tick):
                sim.step(1)
                k = sim.frame_index()
                if render and k is not None and k % every == 0:
                    sim.render()
                    frames_wanted -= 1
        return time.perf_counter() - wall0
    finally:
        sim.close()


def bench_run(
    scenario: str = "traction", estimator: str = "cnn", seconds: float = 5.0, reps: int = 2
) -> dict:
    """Measure (see the module docstring); returns a JSON-ready dict."""
    from teleop.estimators.factory import make_estimator
    from teleop.loop import LockstepLoop
    from teleop.scenarios.scenario import load_scenario

    sc = load_scenario(scenario)
    loops, bares, glue, solve, est_cpu, frames = [], [], [], [], [], 0
    shares: list[dict] = []
    est = make_estimator(estimator)
    for _ in range(reps):
        loop = LockstepLoop(sc, est, seconds=seconds, keep_solutions=True)
        res = loop.run()
        st = res.stage_s
        frames = res.frames_rendered
        bare = _bare(
            sc, loop.sim.config, res.solutions, loop.steps_per_tick, sc.loop.estimate_every,
            est.needs_frame, frames,
        )  # fmt: skip
        loops.append(res.wall_s)
        bares.append(bare)
        glue.append(sum(st[k] for k in ("masters", "mapping", "estimate", "haptics", "trace")))
        solve.append(st["solve"])
        est_cpu.append(res.estimator_cpu_s)
        shares.append({k: v / res.wall_s for k, v in st.items()})
    est.close()
    lw, bw = statistics.median(loops), statistics.median(bares)
    sim_s = seconds
    return {
        "scenario": sc.name,
        "estimator": estimator,
        "sim_s": sim_s,
        "reps": reps,
        "frames_rendered": frames,
        "loop_wall_s": loops,
        "bare_wall_s": bares,
        "overhead_fraction": lw / bw - 1.0,
        "glue_fraction": statistics.median(glue) / bw,
        "solve_fraction": statistics.median(solve) / bw,
        "estimator_cpu_fraction": statistics.median(est_cpu) / bw,
        "real_time_factor_loop": sim_s / lw,
        "real_time_factor_bare": sim_s / bw,
        "time_share_loop": {k: statistics.median(s[k] for s in shares) for k in shares[0]},
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", default="traction")
    parser.add_argument("--estimator", choices=ESTIMATORS, default="cnn")
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated s per repetition")
    parser.add_argument("--reps", type=int, default=2, help="interleaved repetitions")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def main(args: argparse.Namespace) -> int:
    from teleop.errors import ConfigError

    if not 0.1 <= args.seconds <= 600:
        raise ConfigError("--seconds", args.seconds, "in [0.1, 600] s")
    if not 1 <= args.reps <= 20:
        raise ConfigError("--reps", args.reps, "in [1, 20]")
    print(f"bench run: {args.scenario}, {args.estimator}, {args.reps} x {args.seconds:g} s ...",
          file=sys.stderr)  # fmt: skip
    r = bench_run(args.scenario, args.estimator, args.seconds, args.reps)
    if args.json:
        print(json.dumps(r))
        return 0
    print(
        f"loop RTF {r['real_time_factor_loop']:.2f}, bare simulation (same renders) RTF "
        f"{r['real_time_factor_bare']:.2f}: loop overhead {r['overhead_fraction']:+.1%}, "
        f"glue {r['glue_fraction']:.1%}, clamp+IK {r['solve_fraction']:.1%} of the bare time"
    )
    print("time share: " + ", ".join(f"{k} {v:.0%}" for k, v in r["time_share_loop"].items()))
    return 0
