"""`silsim bench sim --compare NAME`: the contact step of two tissue presets, side by side.

Both scenes (robot + tissue, `--physics` vs `--compare`) run the same scripted
press-and-wobble motion (RCM IK at 100 Hz), interleaved step by step in one process, so the
machine's load hits both alike. Two passes:

1. checked: `Simulation.step()` (one 5 ms physics step with its guards and the contact-force
   readout), the joint commands it sends recorded;
2. physics: `mujoco.mj_step` alone, replaying the recorded commands from the same start (the
   trajectory is bit-identical, checked at the end), with the solver's iterations and rows.

A contact step is a step after which a tool tip touches the tissue. Each step is timed by the
thread's CPU clock (`cpu`, blind to preemption by other processes) and the wall clock
(`wall`); ratios are the compared preset's median over the chosen one's (> 1: faster).
"""

from __future__ import annotations

import gc
import time
from typing import NamedTuple

import mujoco
import numpy as np

from robot.errors import InvalidSimOption

__all__ = ["PhysicsCompareResult", "PresetFigures", "compare_presets"]

_CONTROL_EVERY = 2
"""RCM IK every 2nd physics step: a 100 Hz control rate, as in `silsim bench sim`."""


class StepTimes(NamedTuple):
    """Median step time [ms] by the thread CPU clock and the wall clock."""

    cpu_ms: float
    wall_ms: float


class PresetFigures(NamedTuple):
    """Figures of one preset in the side-by-side run."""

    preset: str
    nv: int
    contact_steps: int
    """Steps (of all) after which a tool touches the tissue."""
    contact_step: StepTimes
    """mj_step alone, contact steps."""
    free_step: StepTimes
    """mj_step alone, steps without tissue contact."""
    contact_step_checked: StepTimes
    """Simulation.step() (physics + guards + contact-force readout), contact steps."""
    solver_iterations: float
    """Median CG iterations of a contact step."""
    solver_iterations_free: float
    nefc: float
    """Median constraint rows of a contact step."""
    ncon_tissue: float
    """Median tool-tissue contacts of a contact step."""
    max_force_right_n: float
    warnings: dict[str, int]


class PhysicsCompareResult(NamedTuple):
    """Both presets and the ratios (compared / chosen: > 1 means the chosen one is faster)."""

    seconds_simulated: float
    presets: dict[str, PresetFigures]
    ratio_contact_step_cpu: float
    ratio_contact_step_wall: float
    ratio_contact_step_checked_cpu: float
    ratio_contact_step_checked_wall: float
    ratio_free_step_cpu: float
    cpu_utilisation: float
    """CPU time / wall time of the timed loops (< 1: the machine was contended)."""

    def to_json(self) -> dict:
        d = self._asdict()
        d["presets"] = {
            k: {
                **v._asdict(),
                **{
                    f: getattr(v, f)._asdict()
                    for f in ("contact_step", "free_step", "contact_step_checked")
                },
            }
            for k, v in self.presets.items()
        }
        return d


def _median_ms(values: list[float], mask: np.ndarray) -> float:
    a = np.asarray(values)[mask]
    return float(np.median(a) * 1e3) if a.size else float("nan")


def _times(cpu: list[float], wall: list[float], mask: np.ndarray) -> StepTimes:
    return StepTimes(_median_ms(cpu, mask), _median_ms(wall, mask))


def _ratio(ref: float, new: float) -> float:
    return ref / new if new > 0 and np.isfinite(ref) else float("nan")


def compare_presets(
    preset: str = "default", reference: str = "reference", seconds: float = 6.0
) -> PhysicsCompareResult:
    """Run both tissue presets' robot scenes side by side for `seconds` of sim time."""
    from robot.kinematics.model import load_model
    from robot.kinematics.rcm_ik import RcmIkSolver
    from robot.sim.guards import warning_counts
    from robot.sim.scene import build_scene, scene_config
    from robot.sim.scripts import PressAndWobble
    from robot.sim.simulation import SimConfig, Simulation

    if not 0.1 <= seconds <= 600:
        raise InvalidSimOption("seconds", seconds, "in [0.1, 600] s")
    if preset == reference:
        raise InvalidSimOption("--compare", reference, f"a preset other than {preset!r}")
    names = (preset, reference)
    sims = {}
    for name in names:
        cfg = SimConfig(scene=scene_config(name), render_size_px=64)
        sims[name] = Simulation(cfg, scene=build_scene(cfg.scene))
    dt = {sims[n].dt_s for n in names}
    if len(dt) != 1:
        raise InvalidSimOption("--compare", reference, f"a preset with the timestep of {preset!r}")
    dt_s = dt.pop()
    n = round(seconds / dt_s)
    ik = RcmIkSolver(load_model())
    script = PressAndWobble()
    solutions = [script.solve(ik, k * dt_s) for k in range(0, n, _CONTROL_EVERY)]

    ctrl = {name: np.empty((n, sims[name].model.nu)) for name in names}
    t_chk = {name: ([], []) for name in names}
    touch = {name: np.zeros(n, dtype=bool) for name in names}
    force = dict.fromkeys(names, 0.0)
    sides = ("left", "right")
    gc_was = gc.isenabled()
    gc.disable()
    try:
        cpu0, wall0 = time.process_time(), time.perf_counter()
        for k in range(n):  # pass 1: the checked step, both presets interleaved
            for name in names:
                sim = sims[name]
                if k % _CONTROL_EVERY == 0:
                    sim.set_solution(solutions[k // _CONTROL_EVERY])
                c0, w0 = time.thread_time(), time.perf_counter()
                sim.step()
                w1, c1 = time.perf_counter(), time.thread_time()
                t_chk[name][0].append(c1 - c0)
                t_chk[name][1].append(w1 - w0)
                ctrl[name][k] = sim.data.ctrl
                forces = [sim.contact_force(s) for s in sides]
                touch[name][k] = any(f.n_contacts for f in forces)
                force[name] = max(force[name], forces[1].force_n)

        datas = {}
        for name in names:  # pass 2: mj_step alone, replaying the commands from the start
            sim = sims[name]
            d = mujoco.MjData(sim.model)
            d.qpos[:] = sim.scene.qpos_home
            d.ctrl[:] = sim.scene.ctrl_home
            mujoco.mj_forward(sim.model, d)
            datas[name] = d
        t_phy = {name: ([], []) for name in names}
        iters = {name: np.zeros(n) for name in names}
        nefc = {name: np.zeros(n) for name in names}
        ncon = {name: np.zeros(n) for name in names}
        for k in range(n):
            for name in names:
                m, d = sims[name].model, datas[name]
                d.ctrl[:] = ctrl[name][k]
                c0, w0 = time.thread_time(), time.perf_counter()
                mujoco.mj_step(m, d)
                w1, c1 = time.perf_counter(), time.thread_time()
                t_phy[name][0].append(c1 - c0)
                t_phy[name][1].append(w1 - w0)
                iters[name][k] = d.solver_niter[0]
                nefc[name][k] = d.nefc
                ncon[name][k] = int(np.count_nonzero(d.contact.flex[:, 0] >= 0)) + int(
                    np.count_nonzero(d.contact.flex[:, 1] >= 0)
                )
        cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    finally:
        if gc_was:
            gc.enable()

    figures = {}
    for name in names:
        sim, d = sims[name], datas[name]
        if not np.array_equal(d.qpos, sim.data.qpos):
            raise RuntimeError(f"replay of {name!r} diverged from its checked run")
        c = touch[name]
        figures[name] = PresetFigures(
            preset=name,
            nv=int(sim.model.nv),
            contact_steps=int(c.sum()),
            contact_step=_times(*t_phy[name], c),
            free_step=_times(*t_phy[name], ~c),
            contact_step_checked=_times(*t_chk[name], c),
            solver_iterations=float(np.median(iters[name][c])) if c.any() else float("nan"),
            solver_iterations_free=float(np.median(iters[name][~c])) if (~c).any() else 0.0,
            nefc=float(np.median(nefc[name][c])) if c.any() else 0.0,
            ncon_tissue=float(np.median(ncon[name][c])) if c.any() else 0.0,
            max_force_right_n=force[name],
            warnings=warning_counts(d),
        )
        sim.close()
    a, b = figures[preset], figures[reference]
    return PhysicsCompareResult(
        seconds_simulated=n * dt_s,
        presets=figures,
        ratio_contact_step_cpu=_ratio(b.contact_step.cpu_ms, a.contact_step.cpu_ms),
        ratio_contact_step_wall=_ratio(b.contact_step.wall_ms, a.contact_step.wall_ms),
        ratio_contact_step_checked_cpu=_ratio(
            b.contact_step_checked.cpu_ms, a.contact_step_checked.cpu_ms
        ),
        ratio_contact_step_checked_wall=_ratio(
            b.contact_step_checked.wall_ms, a.contact_step_checked.wall_ms
        ),
        ratio_free_step_cpu=_ratio(b.free_step.cpu_ms, a.free_step.cpu_ms),
        cpu_utilisation=cpu / wall,
    )
