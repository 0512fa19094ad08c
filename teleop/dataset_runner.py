"""Runs one robot-scene dataset sequence through the real loop: the teleop side of
`silsim dataset --scene robot` (perception may not import teleop, so it takes this runner).

Scripted masters follow perception's ProtocolController on the measured force of their
instrument; the start pose and camera module come from the plan, the tissue's fine zone sits
under the pressing instrument (`fine_zone_centre_xy_m`); lighting, tissue colour,
camera jitter, the endoscope's optics (lens distortion, vignetting, white balance, noise) and,
in the cross-specimen regime, stiffness from the simulation's randomiser;
the oracle estimator (so the loop renders only the frames the recorder keeps).
"""

from __future__ import annotations

import dataclasses

from perception.data.robot_plan import ProtocolController, RobotProtocol, RobotSequencePlan
from robot.sim.randomize import DATASET_RANDOMIZATION
from teleop.estimators.factory import make_estimator
from teleop.loop import LockstepLoop
from teleop.masters.base import Master, MasterState
from teleop.masters.scripted import DEFAULT_BUTTONS
from teleop.masters.segments import Segment
from teleop.scenarios.scenario import MasterScript, StartPose, load_scenario

SIDES = ("left", "right")


class ProtocolMaster(Master):
    """A scripted SpaceMouse whose hand follows the protocol on its slave's measured force."""

    def __init__(self, side: str, controller: ProtocolController | None, loop_ref: dict) -> None:
        super().__init__(side)
        self.controller, self.loop_ref = controller, loop_ref

    def _open(self) -> None: ...

    def _close(self) -> None: ...

    def _read(self, t_s: float) -> MasterState:
        buttons = (0,) * len(DEFAULT_BUTTONS)
        if self.controller is None or "loop" not in self.loop_ref:
            return MasterState.rest(t_s, len(DEFAULT_BUTTONS))
        force = float(self.loop_ref["loop"].sim.contact_force(self.name).force_n)
        x, y, z = self.controller.command(t_s, force)
        return MasterState(t_s, x, y, z, 0.0, 0.0, 0.0, buttons)


class _Deferred:
    """Observer placeholder: the recorder needs the loop's simulation, built with the loop."""

    wants_all_frames = False

    def __init__(self) -> None:
        self.target = None

    def on_frame(self, frame) -> None:
        self.target.on_frame(frame)

    def on_tick(self, state) -> None:
        self.target.on_tick(state)

    def close(self) -> None:
        self.target.close()


def fine_zone_centre_xy_m(plan: RobotSequencePlan, start: StartPose) -> tuple[float, float]:
    """Under the pressing instrument's start (before its jitter): the shell is accurate within
    ~4 mm of its fine zone, and the left start is 25 mm from the right one. With both pressing,
    the scenario's centre (near the right tip): the left reads the coarse shell's force."""
    if plan.tools == ("left",):
        return (start.tip_left_m[0], start.tip_left_m[1])
    if plan.tools == ("right",):
        return (start.tip_right_m[0], start.tip_right_m[1])
    return start.tissue_centre_xy_m


def run_sequence(plan: RobotSequencePlan, protocol: RobotProtocol, regime: str, make_recorder):
    base = load_scenario("indentation")

    def moved(tip, offset):
        return tuple(float(a + b) for a, b in zip(tip, offset, strict=True))

    start = dataclasses.replace(
        base.start,
        tip_left_m=moved(base.start.tip_left_m, plan.tip_offset_left_m),
        tip_right_m=moved(base.start.tip_right_m, plan.tip_offset_right_m),
        view_dir=plan.view_dir,
        camera_depth_m=plan.camera_depth_m,
        tissue_centre_xy_m=fine_zone_centre_xy_m(plan, base.start),
    )
    hold = (Segment("hold", protocol.duration_s),)
    scenario = dataclasses.replace(
        base,
        start=start,
        masters=tuple(MasterScript(s, hold) for s in SIDES),
        loop=dataclasses.replace(base.loop, render_size_px=protocol.size_px, tail_s=0.0),
    )
    ref: dict = {}
    controllers = {
        s: ProtocolController(plan, protocol) if s in plan.tools else None for s in SIDES
    }

    def masters(scn, seed):
        return [ProtocolMaster(s, controllers[s], ref) for s in SIDES]

    deferred = _Deferred()
    loop = LockstepLoop(scenario, make_estimator("oracle"), observers=[deferred], masters=masters)
    ref["loop"] = loop
    draw = loop.sim.randomizer(DATASET_RANDOMIZATION).apply(  # optics too
        plan.randomization_seed, stiffness=regime == "cross-specimen"
    )
    deferred.target = make_recorder(loop.sim)
    for m in loop.masters:
        m.connect()
    loop.run()
    return {
        "young_pa": float(loop.sim.scene.tissue.young_pa),
        "foundation_scale": float(loop.sim.scene.tissue.foundation_scale),
        "light_intensity": float(draw.light_intensity),
        "tissue_centre_xy_m": list(start.tissue_centre_xy_m),
        "distortion_k": list(draw.optics.distortion_k) if draw.optics is not None else None,
    }
