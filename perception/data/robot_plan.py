"""The study's protocol in the robot scene: what each recorded sequence does, drawn from a seed.

A sequence presses one instrument (`left` or `right`) or both into the tissue through the
scripted SpaceMouse masters, the master-slave mapping, the RCM IK and the simulation (the
loop drives it; perception only plans and records). Per pressing instrument: hover above the
tissue, then hold one force level in each 1 N bin of 0-5 N in a random order (closed loop on
the measured force, as a surgeon watching the display would), drag tangentially while
pressed (traction) at one of them, and unload. Per sequence: the start pose of the tips and
the camera module (view direction tilted up to `view_tilt_max_rad`, camera depth over the
workspace's range, robot.geometry.CAMERA_DEPTH_RANGE_M), textures, lighting and camera
jitter (robot.sim.randomize), and stiffness in the `cross-specimen` regime.

`ProtocolController` turns the plan into master deflections: a pure function of the time
and the measured force of its instrument, so the loop's scripted master can be a thin
wrapper around it. Deterministic: sequence k depends only on (seed, k).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from perception.errors import DatasetWriteError
from robot.geometry import CAMERA_DEPTH_RANGE_M

__all__ = [
    "ROBOT_PROTOCOLS",
    "ROBOT_SIZE_RANGE_PX",
    "TOOL_CHOICES",
    "ProtocolController",
    "RobotProtocol",
    "RobotSequencePlan",
    "robot_sequence_plan",
]

ROBOT_SIZE_RANGE_PX = (64, 1024)
"""Frame sizes [px] a robot protocol takes (the ROI crops need >= 64 px)."""

TOOL_CHOICES = ("left", "right", "both", "either")
"""Which instrument presses: one, both at once, or either (drawn per sequence)."""


@dataclass(frozen=True)
class RobotProtocol:
    """Timing and ranges of one robot-scene sequence [s, N, m, rad, Hz]."""

    hover_s: float = 1.0
    settle_s: float = 4.0
    """At most this long to reach a level before holding it anyway."""
    hold_s: float = 2.5
    traction_s: float = 3.0
    traction_deflection: float = 0.3
    unload_s: float = 2.0
    force_max_n: float = 4.95
    levels: int = 5
    press_gain_per_n: float = 0.6
    """Master z deflection per newton of force error beyond the mapping's dead zone (closed
    loop), clipped to 0.6: ~3.6 mm/s per N at the mapping's 6 mm/s tip speed."""
    view_tilt_max_rad: float = math.radians(12.0)
    camera_depth_range_m: tuple[float, float] = CAMERA_DEPTH_RANGE_M
    tip_jitter_m: float = 0.002
    """Start of each tip moved by up to this in x and y from the scenario's [m]."""
    size_px: int = 256
    """Render size [px]: the frames the loop renders for its estimator (6 Hz) are recorded."""

    def __post_init__(self) -> None:
        lo, hi = self.camera_depth_range_m
        checks = {
            "hover_s": self.hover_s >= 0,
            "settle_s": self.settle_s > 0,
            "hold_s": self.hold_s > 0,
            "traction_s": self.traction_s >= 0,
            "traction_deflection": 0 <= self.traction_deflection <= 1,
            "unload_s": self.unload_s > 0,
            "force_max_n": 0 < self.force_max_n <= 5.0,
            "levels": 1 <= self.levels <= 10,
            "press_gain_per_n": self.press_gain_per_n > 0,
            "view_tilt_max_rad": 0 <= self.view_tilt_max_rad <= math.radians(15.0),
            "camera_depth_range_m": CAMERA_DEPTH_RANGE_M[0] <= lo <= hi <= CAMERA_DEPTH_RANGE_M[1],
            "tip_jitter_m": 0 <= self.tip_jitter_m <= 0.01,
            "size_px": ROBOT_SIZE_RANGE_PX[0] <= self.size_px <= ROBOT_SIZE_RANGE_PX[1],
        }
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            raise DatasetWriteError("<robot protocol>", f"invalid field(s) {bad}: {self}")

    @property
    def duration_s(self) -> float:
        """Longest simulated time of one sequence [s]."""
        per_level = self.settle_s + self.hold_s
        return self.hover_s + self.levels * per_level + self.traction_s + self.unload_s


ROBOT_PROTOCOLS: dict[str, RobotProtocol] = {
    "paper": RobotProtocol(),
    "tiny": RobotProtocol(
        hover_s=0.3,
        settle_s=2.0,
        hold_s=0.4,
        traction_s=0.6,
        unload_s=0.8,
        force_max_n=2.0,
        levels=2,
        size_px=128,
    ),
}


class RobotSequencePlan(NamedTuple):
    """What sequence k does (all drawn from (seed, k))."""

    sequence_id: str
    tools: tuple[str, ...]
    levels_n: tuple[float, ...]
    """Held levels, one per 1 N bin, in the visiting order (the same for both tools)."""
    traction_level: int
    view_dir: tuple[float, float, float]
    camera_depth_m: float
    tip_offset_left_m: tuple[float, float, float]
    """Added to the scenario's start of the left tip [m] (x, y; z 0)."""
    tip_offset_right_m: tuple[float, float, float]
    specimen: int
    randomization_seed: int


def robot_sequence_plan(
    seed: int,
    k: int,
    protocol: RobotProtocol,
    tools: str = "either",
) -> RobotSequencePlan:
    """The plan of sequence k; `tools` one of TOOL_CHOICES."""
    if tools not in TOOL_CHOICES:
        from perception.errors import UnknownChoice

        raise UnknownChoice("tools", tools, TOOL_CHOICES)
    rng = np.random.default_rng([seed, k, 7])
    width = protocol.force_max_n / protocol.levels
    levels = [float(rng.uniform(i * width, (i + 1) * width)) for i in range(protocol.levels)]
    order = rng.permutation(protocol.levels)
    which = tools if tools != "either" else ("left", "right")[k % 2]
    chosen = ("left", "right") if which == "both" else (which,)
    tilt = protocol.view_tilt_max_rad * math.sqrt(float(rng.random()))
    azimuth = float(rng.uniform(0, 2 * math.pi))
    view = (
        math.sin(tilt) * math.cos(azimuth),
        math.sin(tilt) * math.sin(azimuth),
        -math.cos(tilt),
    )
    jitter = rng.uniform(-1, 1, (2, 2)) * protocol.tip_jitter_m

    return RobotSequencePlan(
        sequence_id=f"rob{k:04d}",
        tools=chosen,
        levels_n=tuple(levels[i] for i in order),
        traction_level=int(rng.integers(protocol.levels)),
        view_dir=view,
        camera_depth_m=float(rng.uniform(*protocol.camera_depth_range_m)),
        tip_offset_left_m=(float(jitter[0, 0]), float(jitter[0, 1]), 0.0),
        tip_offset_right_m=(float(jitter[1, 0]), float(jitter[1, 1]), 0.0),
        specimen=k % 6,
        randomization_seed=int(rng.integers(2**31)),
    )


class ProtocolController:
    """Master deflections (x, y, z) in [-1, 1] for one pressing instrument of a plan.

    Phases: hover (hands off), then per level `settle` (z ~ force error until within
    0.05 N for 0.2 s or `settle_s`) and `hold` (still ~ error, so the level is kept),
    traction (y deflection out and back while holding) after its level, then unload (z up).
    `command(t_s, force_n)` is called once per control tick with the measured force [N];
    `dead_zone` is the mapping's, so small corrections still move the tool.
    """

    def __init__(
        self, plan: RobotSequencePlan, protocol: RobotProtocol, dead_zone: float = 0.0
    ) -> None:
        self.plan, self.protocol, self.dead_zone = plan, protocol, float(dead_zone)
        self._level = 0
        self._phase = "hover"
        self._phase_t0 = 0.0
        self._within_s = 0.0
        self._last_t: float | None = None

    @property
    def phase(self) -> str:
        return self._phase

    def _enter(self, phase: str, t_s: float) -> None:
        self._phase, self._phase_t0, self._within_s = phase, t_s, 0.0

    def command(self, t_s: float, force_n: float) -> tuple[float, float, float]:
        p = self.protocol
        dt = 0.0 if self._last_t is None else max(0.0, t_s - self._last_t)
        self._last_t = t_s
        elapsed = t_s - self._phase_t0
        if self._phase == "hover":
            if elapsed >= p.hover_s:
                self._enter("settle", t_s)
            return (0.0, 0.0, 0.0)
        if self._phase == "unload":
            return (0.0, 0.0, 0.8 if force_n > 0.0 or elapsed < 0.5 else 0.0)
        target = self.plan.levels_n[self._level]
        err = target - (force_n if math.isfinite(force_n) else 0.0)
        z = -self._beyond_dead_zone(float(np.clip(p.press_gain_per_n * err, -0.6, 0.6)))
        y = 0.0
        if self._phase == "settle":
            self._within_s = self._within_s + dt if abs(err) < 0.05 else 0.0
            if self._within_s >= 0.2 or elapsed >= p.settle_s:
                self._enter("hold", t_s)
        elif self._phase == "hold":
            if elapsed >= p.hold_s:
                if self._level == self.plan.traction_level and p.traction_s > 0:
                    self._enter("traction", t_s)
                else:
                    self._next(t_s)
        elif self._phase == "traction":
            y = p.traction_deflection * math.sin(2 * math.pi * elapsed / max(p.traction_s, 1e-9))
            if elapsed >= p.traction_s:
                self._next(t_s)
        return (0.0, y, z)

    def _beyond_dead_zone(self, d: float) -> float:
        """The deflection whose mapped speed is d x full speed (the mapping removes the dead
        zone and rescales); -z presses (down)."""
        if abs(d) < 1e-3:
            return 0.0
        return math.copysign(self.dead_zone + (1.0 - self.dead_zone) * abs(d), d)

    def _next(self, t_s: float) -> None:
        self._level += 1
        self._enter("unload" if self._level >= len(self.plan.levels_n) else "settle", t_s)

    @property
    def done(self) -> bool:
        return self._phase == "unload"
