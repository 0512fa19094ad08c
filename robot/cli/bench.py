"""`silsim bench sim`: physics steps/s, real-time factor and render cost of the default scene.

The default scene (robot + tissue, tissue preset `--physics`) runs the scripted
press-and-wobble motion (RCM IK at 100 Hz, targets slew-limited every 5 ms physics step, the
right tool pressing the tissue) in lockstep on one thread, rendering the endoscope at 60 FPS
of simulated time at `--size`. Render cost is also measured alone at 384, 224 and 128 px.
Timings on a shared machine are inflated by the other load (`cpu_utilisation` < 1 says so).

`--compare NAME` instead runs the physics of two tissue presets side by side (see
robot.cli.bench_compare): the contact step of each and their ratio.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from robot.errors import InvalidSimOption

if TYPE_CHECKING:
    from robot.cli.bench_compare import PhysicsCompareResult

__all__ = ["SimBenchResult", "add_arguments", "main", "run_bench"]

_CONTROL_EVERY = 2
"""RCM IK every 2nd physics step: a 100 Hz control rate (the master device runs 60-125 Hz)."""


class RenderCost(NamedTuple):
    """Median and 95th percentile of a duration [ms]."""

    median: float
    p95: float


class SimBenchResult(NamedTuple):
    """Figures of one benchmark run."""

    seconds_simulated: float
    size_px: int
    physics_steps_per_s: float
    real_time_factor: float
    render_ms: dict[str, RenderCost]
    """Render alone, back to back, at each size."""
    render_ms_in_loop: RenderCost
    """The frames of the lockstep run (between physics steps: colder caches)."""
    step_ms: RenderCost
    """One physics step with its checks, in the lockstep run."""
    contact_step_ms: RenderCost
    """The same, over the steps after which a tool touches the tissue."""
    physics: str
    """Tissue preset (robot/sim/presets/tissue.toml)."""
    model_compile_s: float
    scene_build_s: float
    time_share: dict[str, float]
    frames: int
    real_time_factor_overlapped: float
    """The same run with the render on a second thread, overlapping the next physics steps."""
    cpu_utilisation: float
    """Process CPU time / wall time of the lockstep run (< 1: the machine was contended)."""
    nv: int
    max_force_right_n: float
    rcm_error_p99_m: float
    closure_residual_max_m: float

    def to_json(self) -> dict:
        d = self._asdict()
        d["render_ms"] = {k: v._asdict() for k, v in self.render_ms.items()}
        d["render_ms_in_loop"] = self.render_ms_in_loop._asdict()
        d["step_ms"] = self.step_ms._asdict()
        d["contact_step_ms"] = self.contact_step_ms._asdict()
        return d


def _stats_ms(samples_s: list[float]) -> RenderCost:
    if not samples_s:
        return RenderCost(float("nan"), float("nan"))
    return RenderCost(float(np.median(samples_s) * 1e3), float(np.percentile(samples_s, 95) * 1e3))


def _render_cost(sim: object, size: int, n: int) -> RenderCost:
    from robot.sim.render import EndoscopeRenderer

    r = EndoscopeRenderer(sim.model, size)  # type: ignore[attr-defined]
    try:
        r.render(sim.data, "endoscope")  # type: ignore[attr-defined]
        ts = []
        for _ in range(n):
            t0 = time.perf_counter()
            r.render(sim.data, "endoscope")  # type: ignore[attr-defined]
            ts.append(time.perf_counter() - t0)
    finally:
        r.close()
    return _stats_ms(ts)


def _overlapped_rtf(cfg: object, scene: object, ik: object, script: object, n: int) -> float:
    """RTF of the same lockstep run with the frames drawn on a worker thread."""
    from robot.sim.async_render import AsyncEndoscopeRenderer
    from robot.sim.simulation import Simulation

    sim = Simulation(cfg, scene=scene)  # type: ignore[arg-type]
    with AsyncEndoscopeRenderer(sim.model, "endoscope", cfg.render_size_px) as r:  # type: ignore[attr-defined]
        r.submit(sim.data, 0.0, 0)  # opens the GL context before the clock starts
        r.result()
        wall0 = time.perf_counter()
        for k in range(n):
            if k % _CONTROL_EVERY == 0:
                sim.set_solution(script.solve(ik, k * sim.dt_s))  # type: ignore[attr-defined]
            sim.step()
            index = sim.frame_index()
            if index is not None:
                r.submit(sim.data, sim.time_s, index)
                sim.reading()
        r.result()
        wall = time.perf_counter() - wall0
    return n * sim.dt_s / wall


def run_bench(
    seconds: float = 5.0,
    size_px: int = 128,
    render_sizes: tuple[int, ...] = (384, 224, 128),
    physics: str = "default",
) -> SimBenchResult:
    """Build the default scene (tissue preset `physics`), run it in lockstep for `seconds` of
    sim time, measure."""
    from robot.kinematics.model import load_model
    from robot.kinematics.rcm_ik import RcmIkSolver
    from robot.sim.scene import build_scene, scene_config
    from robot.sim.scripts import PressAndWobble
    from robot.sim.simulation import SimConfig, Simulation

    if not 0.1 <= seconds <= 600:
        raise InvalidSimOption("seconds", seconds, "in [0.1, 600] s")
    cfg = SimConfig(scene=scene_config(physics), render_size_px=size_px)
    scene = build_scene(cfg.scene)
    ik = RcmIkSolver(load_model())
    script = PressAndWobble()
    n = round(seconds / scene.model.opt.timestep)
    solutions = [script.solve(ik, k * scene.model.opt.timestep) for k in range(2)]
    del solutions  # warm the IK's code paths before timing

    sim = Simulation(cfg, scene=scene)
    sim.render()  # opens the GL context (~0.1 s) before the clock starts
    t_phys = t_ctrl = t_render = 0.0
    frames = 0
    rcm, residual, force = [], 0.0, 0.0
    step_s: list[float] = []
    touching: list[bool] = []
    render_s: list[float] = []
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for k in range(n):
        t0 = time.perf_counter()
        if k % _CONTROL_EVERY == 0:
            sim.set_solution(script.solve(ik, k * sim.dt_s))
        t1 = time.perf_counter()
        sim.step()
        t2 = time.perf_counter()
        t_ctrl += t1 - t0
        t_phys += t2 - t1
        step_s.append(t2 - t1)
        touching.append(any(sim.contact_force(s).n_contacts for s in ("left", "right")))
        if sim.frame_due():
            sim.render()
            frames += 1
            render_s.append(time.perf_counter() - t2)
            t_render += render_s[-1]
            r = sim.reading()  # ground truth at frame times (what a dataset/loop would log)
            rcm.append(max(r.tools[s].shaft.rcm_error_m for s in r.tools))
            residual = max(residual, r.closure_residual_m)
            force = max(force, r.tools["right"].contact.force_n)
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    sim.close()
    rtf_overlapped = _overlapped_rtf(cfg, scene, ik, script, n)
    costs = {str(s): _render_cost(sim, s, 60) for s in render_sizes}
    other = max(wall - t_phys - t_ctrl - t_render, 0.0)
    share = {
        "physics": t_phys / wall,
        "control_ik": t_ctrl / wall,
        "render": t_render / wall,
        "other": other / wall,
    }
    return SimBenchResult(
        seconds_simulated=n * sim.dt_s,
        size_px=size_px,
        physics_steps_per_s=n / t_phys,
        real_time_factor=n * sim.dt_s / wall,
        render_ms=costs,
        render_ms_in_loop=_stats_ms(render_s),
        step_ms=_stats_ms(step_s),
        contact_step_ms=_stats_ms([t for t, c in zip(step_s, touching, strict=True) if c]),
        physics=physics,
        model_compile_s=scene.compile_s,
        scene_build_s=scene.build_s,
        time_share=share,
        frames=frames,
        real_time_factor_overlapped=rtf_overlapped,
        cpu_utilisation=cpu / wall,
        nv=int(sim.model.nv),
        max_force_right_n=force,
        rcm_error_p99_m=float(np.percentile(rcm, 99)) if rcm else float("nan"),
        closure_residual_max_m=residual,
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds [s]")
    parser.add_argument(
        "--size",
        type=int,
        default=128,
        help="endoscope render size during the run [px] (the CNN input size: "
        "128 for the shipped estimator)",
    )
    parser.add_argument(
        "--physics",
        default="default",
        help="tissue physics preset (robot/sim/presets/tissue.toml: default, reference, shell_2mm)",
    )
    parser.add_argument(
        "--compare",
        default=None,
        metavar="PRESET",
        help="instead: run the physics of --physics and PRESET side by side (e.g. reference) "
        "and print each one's contact step and the ratio",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _print_compare(res: PhysicsCompareResult) -> None:
    print(f"{'':28s}" + "".join(f"{name:>14s}" for name in res.presets))
    rows = [
        ("nv", lambda f: f"{f.nv:d}"),
        ("contact steps", lambda f: f"{f.contact_steps:d}"),
        ("contact step cpu [ms]", lambda f: f"{f.contact_step.cpu_ms:.3f}"),
        ("contact step wall [ms]", lambda f: f"{f.contact_step.wall_ms:.3f}"),
        ("free step cpu [ms]", lambda f: f"{f.free_step.cpu_ms:.3f}"),
        ("checked contact step [ms]", lambda f: f"{f.contact_step_checked.cpu_ms:.3f}"),
        ("CG iterations (contact)", lambda f: f"{f.solver_iterations:.0f}"),
        ("constraint rows (contact)", lambda f: f"{f.nefc:.0f}"),
        ("tissue contacts", lambda f: f"{f.ncon_tissue:.0f}"),
        ("max right force [N]", lambda f: f"{f.max_force_right_n:.3f}"),
        ("MuJoCo warnings", lambda f: str(f.warnings or "none")),
    ]
    for label, fmt in rows:
        print(f"{label:28s}" + "".join(f"{fmt(f):>14s}" for f in res.presets.values()))
    print(
        f"ratio (contact step)        cpu {res.ratio_contact_step_cpu:.2f}x, wall "
        f"{res.ratio_contact_step_wall:.2f}x; with the guards cpu "
        f"{res.ratio_contact_step_checked_cpu:.2f}x, wall "
        f"{res.ratio_contact_step_checked_wall:.2f}x; free step cpu "
        f"{res.ratio_free_step_cpu:.2f}x (CPU use {res.cpu_utilisation:.0%} of wall)"
    )


def main(args: argparse.Namespace) -> int:
    from robot.sim.tissue import tissue_preset_names

    if not 16 <= args.size <= 2048:
        raise InvalidSimOption("--size", args.size, "an int in [16, 2048]")
    for flag in ("physics", "compare"):
        value = getattr(args, flag)
        if value is not None and value not in tissue_preset_names():
            raise InvalidSimOption(f"--{flag}", value, list(tissue_preset_names()))
    if args.compare is not None:
        from robot.cli.bench_compare import compare_presets

        print(
            f"bench sim: {args.physics} vs {args.compare}, {args.seconds:g} s of sim time ...",
            file=sys.stderr,
        )
        cmp = compare_presets(args.physics, args.compare, args.seconds)
        if args.json:
            print(json.dumps(cmp.to_json()))
        else:
            _print_compare(cmp)
        return 0
    print(f"bench sim: {args.seconds:g} s of sim time at {args.size} px ...", file=sys.stderr)
    res = run_bench(args.seconds, args.size, physics=args.physics)
    if args.json:
        print(json.dumps(res.to_json()))
        return 0
    print(f"physics_steps_per_s  {res.physics_steps_per_s:9.1f}   (nv {res.nv}, {res.physics})")
    print(
        f"real_time_factor     {res.real_time_factor:9.2f}   (physics + IK + 60 FPS render at "
        f"{res.size_px} px, one thread; CPU use {res.cpu_utilisation:.0%} of wall)"
    )
    print(f"  overlapped         {res.real_time_factor_overlapped:9.2f}   (render on a 2nd thread)")
    print(
        f"step_ms              median {res.step_ms.median:6.2f}  p95 {res.step_ms.p95:6.2f}"
        "   (one 5 ms physics step with its checks)"
    )
    print(
        f"  in contact         median {res.contact_step_ms.median:6.2f}  p95 "
        f"{res.contact_step_ms.p95:6.2f}   (steps with a tool on the tissue)"
    )
    for size, c in res.render_ms.items():
        print(f"render_ms @{size:>4}     median {c.median:6.2f}  p95 {c.p95:6.2f}")
    c = res.render_ms_in_loop
    print(
        f"render_ms in loop    median {c.median:6.2f}  p95 {c.p95:6.2f}   (@{res.size_px}, "
        "between physics steps)"
    )
    print(
        f"model_compile_s      {res.model_compile_s:9.3f}   (scene build {res.scene_build_s:.3f})"
    )
    print("time share           " + ", ".join(f"{k} {v:.0%}" for k, v in res.time_share.items()))
    print(
        f"checks               max force {res.max_force_right_n:.2f} N, RCM error p99 "
        f"{res.rcm_error_p99_m * 1e3:.3f} mm, closure residual max "
        f"{res.closure_residual_max_m * 1e6:.1f} um"
    )
    return 0
