"""A stand-in for the loop: the simulation driven by the press-and-wobble script, turned into
TickStates for the view's observers (examples, tests and the docs' screenshot use it until the
lockstep loop drives them).

Per control tick (100 Hz) the RCM IK solves the script's targets, the simulation steps, and an
oracle estimator (the true force plus seeded noise, one estimate per 10th endoscope frame,
i.e. 6 Hz) feeds the haptic mapping; a tip starting or ending contact with the tissue is an
event. The right tool presses 9.5 mm deep at t = press_period_s / 2 (into the Red band).

    python -m teleop.view.demo --seconds 10 --out DIR --html DIR/replay.html
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from teleop.tick import InstrumentTick, TickState

__all__ = ["DemoRun", "SyntheticRun", "q_from_mujoco"]

SIDES = ("left", "right")


class _Estimate(NamedTuple):
    force_n: float
    sigma_n: float
    t_exposure_s: float


def q_from_mujoco(mj_model: object, pin_model: object, qpos: np.ndarray) -> np.ndarray:
    """Pinocchio configuration from MuJoCo qpos, joints matched by name (the inverse of
    robot.sim.scene.qpos_from_pinocchio; free-joint quaternion w x y z -> x y z w)."""
    import mujoco
    import pinocchio as pin

    q = pin.neutral(pin_model)
    for jid in range(1, pin_model.njoints):  # type: ignore[attr-defined]
        name = pin_model.names[jid]  # type: ignore[attr-defined]
        j = pin_model.joints[jid]  # type: ignore[attr-defined]
        mj = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, name)
        adr = mj_model.jnt_qposadr[mj]  # type: ignore[attr-defined]
        if j.nq == 7:
            x = qpos[adr : adr + 7]
            q[j.idx_q : j.idx_q + 7] = [x[0], x[1], x[2], x[4], x[5], x[6], x[3]]
        else:
            q[j.idx_q : j.idx_q + j.nq] = qpos[adr : adr + j.nq]
    return q


@dataclass(frozen=True)
class DemoRun:
    """The scripted run (SI units)."""

    seconds: float = 10.0
    control_rate_hz: float = 100.0
    press_depth_m: float = 0.0095
    press_period_s: float = 8.0
    noise_n: float = 0.1
    sigma_n: float = 0.12
    frame_size_px: int = 128
    record_frame_every: int = 6  # of the 60 FPS frames: 10 Hz for the replay
    seed: int = 0

    def ticks(self, frames: list | None = None, faces: list | None = None) -> Iterator[TickState]:
        """TickStates of the run; rendered frames (robot Frame) are appended to `frames`, the
        tissue's triangles (flex_faces) to `faces` once the simulation is built."""
        from haptics.bands import Gate
        from haptics.config import HapticConfig
        from haptics.mapper import HapticMapper
        from robot.kinematics.model import load_model
        from robot.kinematics.rcm_ik import RcmIkSolver
        from robot.sim.scripts import PressAndWobble
        from robot.sim.simulation import SimConfig, Simulation
        from teleop.view.mesh import flex_faces

        rng = np.random.default_rng(self.seed)
        robot = load_model()
        ik = RcmIkSolver(robot)
        script = PressAndWobble(
            press_depth_m=self.press_depth_m, press_period_s=self.press_period_s
        )
        cfg = HapticConfig()
        mappers = {s: HapticMapper(cfg) for s in SIDES}
        held = {s: (math.nan, math.nan, "unknown", True, 0.0, False) for s in SIDES}
        in_contact = dict.fromkeys(SIDES, False)
        with Simulation(SimConfig(render_size_px=self.frame_size_px)) as sim:
            tissue = sim.scene.tissue
            self_faces = flex_faces(sim.model, tissue.flex_id)
            if faces is not None:
                faces.append(self_faces)
            n_sub = max(1, round(1.0 / (self.control_rate_hz * sim.dt_s)))
            n_ticks = round(self.seconds * self.control_rate_hz)
            for _ in range(n_ticks):
                sim.set_solution(script.solve(ik, sim.data.time + n_sub * sim.dt_s))
                events: list[str] = []
                for _ in range(n_sub):
                    sim.step()
                    index = sim.frame_index()
                    if index is None or (index % 10 and index % self.record_frame_every):
                        continue
                    t = sim.time_s
                    if frames is not None and index % self.record_frame_every == 0:
                        frames.append(sim.render())
                    if index % 10 == 0:  # the estimator's frame: one oracle estimate
                        for side in SIDES:
                            f = sim.contact_force(side).force_n + rng.normal(0, self.noise_n)
                            est = _Estimate(max(f, 0.0), self.sigma_n, t)
                            cmd = mappers[side].update(est, t)
                            held[side] = (
                                est.force_n,
                                est.sigma_n,
                                cmd.band.value,
                                cmd.gate is not Gate.NONE,
                                cmd.amplitude * 12.0,  # Omega 7: 12 N full scale
                                cmd.warning,
                            )
                reading = sim.reading()
                instruments = {}
                for side in SIDES:
                    tool = reading.tools[side]
                    touching = tool.contact.n_contacts > 0
                    if touching != in_contact[side]:
                        what = "touches" if touching else "leaves"
                        events.append(f"collision: {side} tip {what} the tissue")
                        in_contact[side] = touching
                    est_n, sig_n, band, withheld, cmd_n, warning = held[side]
                    instruments[side] = InstrumentTick(
                        float(tool.contact.force_n),
                        est_n,
                        sig_n,
                        band,
                        withheld,
                        cmd_n,
                        warning,
                        tuple(float(x) for x in tool.T_world_tip[:3, 3]),  # type: ignore[arg-type]
                    )
                yield TickState(
                    reading.t_s,
                    q_from_mujoco(sim.model, robot.model, sim.data.qpos),
                    tissue.vertices_w(sim.data),
                    instruments,
                    tuple(events),
                )

    def run(self, observers: Sequence[object]) -> int:
        """Feed every observer each tick (and `on_frame` to those that have it); close them.
        Returns the number of ticks."""
        frames: list = []
        faces: list = []
        n = 0
        try:
            for state in self.ticks(frames, faces):
                if faces:  # the recorder's triangles: the simulation's flex
                    for obs in observers:
                        if getattr(obs, "faces", False) is None:
                            obs.faces = faces[0]  # type: ignore[attr-defined]
                    faces.clear()
                for obs in observers:
                    obs.on_tick(state)  # type: ignore[attr-defined]
                    on_frame = getattr(obs, "on_frame", None)
                    if on_frame is not None:
                        for fr in frames:
                            on_frame(fr)
                frames.clear()
                n += 1
        finally:
            for obs in observers:
                obs.close()  # type: ignore[attr-defined]
        return n


@dataclass(frozen=True)
class SyntheticRun:
    """TickStates without physics, for fast tests: the script's RCM IK solutions, a flat
    graded tissue with a dent under the right tip, a right force rising as a raised cosine
    to `peak_n` at the middle of the run (Red there), the left one at `left_n` (Green), an
    oracle estimate (sigma 0.1 N), and one clamp event at a quarter of the run."""

    seconds: float = 2.0
    control_rate_hz: float = 50.0
    peak_n: float = 5.4
    left_n: float = 0.6

    def ticks(self) -> Iterator[TickState]:
        from haptics.bands import Gate, classify
        from haptics.config import HapticConfig
        from robot.geometry import SITE_CENTRE_W_M
        from robot.kinematics.model import load_model
        from robot.kinematics.rcm_ik import RcmIkSolver
        from robot.sim.scripts import PressAndWobble
        from robot.sim.tissue import TissueConfig, graded_axis_m

        robot = load_model()
        ik, script, cfg = RcmIkSolver(robot), PressAndWobble(), HapticConfig()
        x = graded_axis_m(TissueConfig())
        gx, gy = np.meshgrid(x, x, indexing="ij")
        cx, cy, cz = SITE_CENTRE_W_M  # the default scene's shell, flat at the contact site
        rest = np.stack([gx.ravel() + cx, gy.ravel() + cy, np.full(gx.size, cz)], axis=1)
        n = round(self.seconds * self.control_rate_hz)
        for k in range(n + 1):
            t = k / self.control_rate_hz
            left, right, _ = script.targets(t)
            f_right = self.peak_n * (1 - math.cos(2 * math.pi * t / self.seconds)) / 2
            verts = rest.copy()
            r2 = (verts[:, 0] - right[0]) ** 2 + (verts[:, 1] - right[1]) ** 2
            verts[:, 2] -= 0.0018 * f_right * np.exp(-r2 / (2 * 0.004**2))
            instruments = {}
            for side, f, tip in (("left", self.left_n, left), ("right", f_right, right)):
                g = classify(f, 0.1, cfg, t)
                withheld = g.gate is not Gate.NONE
                instruments[side] = InstrumentTick(
                    f,
                    f,
                    0.1,
                    g.band.value,
                    withheld,
                    0.0 if withheld else 2.0 * f,
                    withheld,
                    tuple(float(c) for c in tip),  # type: ignore[arg-type]
                )
            events = ("clamp: right tip target clamped to the workspace",) if k == n // 4 else ()
            yield TickState(t, script.solve(ik, t).q, verts, instruments, events)


def main(argv: Sequence[str] | None = None) -> int:
    from teleop.view.recorder import ReplayRecorder

    p = argparse.ArgumentParser(
        prog="python -m teleop.view.demo", description=__doc__.splitlines()[0]
    )
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--out", required=True, help="output folder (replay.npz goes here)")
    p.add_argument("--html", default=None, help="also write the replay page here")
    args = p.parse_args(argv)
    rec = ReplayRecorder(
        args.out, html_path=args.html, title=f"demo: press and wobble, {args.seconds:g} s"
    )
    n = DemoRun(seconds=args.seconds).run([rec])
    print(
        f"{n} ticks -> {rec.replay_path}"
        + (f", {args.html} ({rec.page_bytes} B)" if args.html else "")
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
